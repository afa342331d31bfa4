"""The region-of-attraction criterion of attraction.m, one place for the acrobot's ``roa`` stage and for
system files (``generic_control``): a run lasts HORIZON seconds; it has diverged once a coordinate is GUARD
or more from the upright point, and converged when every state is within CONVERGED_TOL of it at the end."""

HORIZON = 10.0  # s, as attraction.m
GUARD = 3.0  # rad (or m): the memo's simulation stops at |theta| > 3
CONVERGED_TOL = 1e-3  # max_i |x_i - upright_i| at HORIZON
