"""Stage 'exact-check' (placeholder until issue 2 lands)."""

from acrobotctl.errors import NotImplementedStage

STAGE_VERSION = 0


def compute(params, *, options, inputs):
    raise NotImplementedStage("stage 'exact-check' is not implemented yet (issue 2)")
