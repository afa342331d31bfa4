"""One module per stage; the stage table (name, inputs, options, artifact, module) is ``acrobotctl.pipeline.STAGES``."""
