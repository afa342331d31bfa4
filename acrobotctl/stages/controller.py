"""Stage 'synthesize' (placeholder until issue 3 lands)."""

from acrobotctl.errors import NotImplementedStage

STAGE_VERSION = 0


def compute(params, *, options, inputs):
    raise NotImplementedStage("stage 'synthesize' is not implemented yet (issue 3)")
