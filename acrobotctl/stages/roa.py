"""Stage 'roa' (placeholder until issue 4 lands)."""

from acrobotctl.errors import NotImplementedStage

STAGE_VERSION = 0


def compute(params, *, options, inputs):
    raise NotImplementedStage("stage 'roa' is not implemented yet (issue 4)")
