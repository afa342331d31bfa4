"""One module per stage; the registry (name -> module) is ``acrobotctl.pipeline.STAGE_MODULES``."""
