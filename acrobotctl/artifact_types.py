"""The typed artifact of every stage: one frozen dataclass each, fields = the stage's own keys.

Each class's docstring is the documentation of its artifact: ``docs/artifacts/<stage>.md`` is generated
from it (``python -m acrobotctl.artifact_types docs/artifacts``; a test fails when the files are stale).
The first line names the stored file; the rest is Markdown. Values are JSON types (lists, dicts, floats),
exactly as stored; fields a stage does not always write default to :data:`~acrobotctl.artifacts.ABSENT`.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from acrobotctl.artifacts import ABSENT, Artifact
from acrobotctl.errors import StageError


@dataclass(frozen=True)
class EquilibriumManifold(Artifact):
    r"""Artifact of stage `equilibrium` (memo §2 Figs. 3–4, §4.2, Appendix A)

    Every artifact is stored as `RESULTS/<set>/<stage>/<key16>.json` (one file per variant; `acrobotctl
    <stage> --json` prints it) and also has `meta` (stage, key, inputs, options, package version, seconds,
    content_sha256) and `claims` (list of `{id, memo, computed, agrees, note, where, tolerance, affects, kind, basis}`).

    Claim fields common to every stage: `kind` is `"memo"` (a result the memo prints or states, judged against
    the computation; only these count as reproduced or errata in the report) or `"check"` (an internal
    consistency or design check; the report lists them in `checks.csv|md`, not counted). `basis` is the list of
    dotted paths into the artifact's own keys (list indices as integers, e.g. `"points.0.d2_rel"`) from which
    the verdict is judged. Each stage module has `judge(params, options, data) -> list[Claim]`, which
    re-derives every claim from the artifact's data alone (`data` = the artifact without `meta` and
    `claims`): `judge(params, artifact["meta"]["options"], data)` returns exactly `artifact["claims"]`
    (tests/unit/test_claims_registry.py checks this, and that perturbing a memo claim's basis can flip it).

    Options: `samples` (int in [3, 200001], default 361; CLI `--samples`), `fit_range` (null: choose the
    range as described under `beta_fit`; or R in (0, π]).

    Angles in rad, torques in N·m, lengths in m. θ1 is measured from the upright vertical, θ2 relative to link 1.

    | key | type | meaning |
    |---|---|---|
    | `inverted` | `{theta2, theta1, trim}` lists | centre of mass above the bar: θ1 = −β(θ2), θ2 on `samples` points of [−π, π]; `trim` u0 = −e sin(θ1+θ2) |
    | `hanging` | same | centre of mass below the bar: θ1 = π − β(θ2), wrapped to [−π, π) |
    | `residual` | `{inverted, hanging}` float | max \|f(x0) + g(x0) u0\| over each component's samples |
    | `residual_max` | float | the larger of the two |
    | `theta1_range` | `[min, max]` | θ1 range of the sampled inverted component |
    | `theta1_range_closed_form` | `[-w, w]` | w = asin(e/d) for d > e, π/2 for d = e (the θ2 = ±π line then adds every θ1), π for d < e |
    | `theta1_gap` | list of `[lo, hi]` | θ1 intervals where the inverted acrobot cannot balance (the "gap", from `theta1_coverage`); `[]` if none |
    | `theta1_coverage` | object | measured gap: the θ1 held with the centre of mass at or above the bar (inverted curve, and the equilibria of the line θ2 = π with V ≥ 0), sorted round the circle; `largest_uncovered_interval` `[lo, hi]` (hi may exceed π), `largest_uncovered_width` [rad], `gap_min_width` (0.5 rad: wider is a gap), `covered_by` |
    | `coefficients` | `{a, b, c, d, e}` | the memo's a = (m1+m2) l1², b = m2 l2², c = m2 l1 l2 [kg m²], d = g(m1+m2)l1, e = g m2 l2 [N m] (Section 2) |
    | `d_equals_e` | bool | d = e exactly (sympy, rational parameters) |
    | `components` | object | components of the equilibrium set counted on the samples: `count`, `sizes`, `curves` (labels in each component: `inverted`, `hanging`, `theta2 = pi line`), `samples_kept`, `samples_total`, `coincide_tol`, `method` (union-find over neighbours along each curve and coincident torus points) |
    | `connected` | bool | `components.count == 1` |
    | `printed_equations` | object | the memo's printed pair on the computed set: `condition_residual_max` (max \|d sin θ2 + e sin(θ1+θ2)\|), `trim_difference_max` (max \|e sin(θ1+θ2) − u0\|), `corrected_condition_residual_max` |
    | `theta2_pi_line` | object | the line θ2 = π sampled in θ1 (73 points plus the curves' end points): `theta1`, `residual` (max \|f + g u0\| with u0 = −e sin(θ1+π)), `is_equilibrium` (residual < 1e-9) |
    | `balanced_lines` | object | `inverted_max_abs_theta1_plus_half_theta2`, `hanging_max_abs_theta1_plus_half_theta2_minus_pi` (0 for d = e) |
    | `beta_eq20_max_diff` | float or null | max \|eq. (20) as printed − β\| (points where its root vanishes excluded) |
    | `x2_section42_max_diff` | float | max \|printed x2 − (θ1 + β)\| of Section 4.2 |
    | `beta_linear` | object | Fig. 15: `range` [−π/2, π/2], `samples`, `slope` (β′(0)), `max_abs_error` of β − slope·θ2 there, `at_theta2`, `max_abs_beta`, `lsq_slope` and `lsq_max_abs_error` (least-squares line through 0), `max_abs_error_whole_circle` |
    | `model_equations` | object | eqs. (1)–(3) vs the Lagrangian: `M`, `C`, `G`: `{derived_minus_printed` (strings), `difference_is_zero}`; `M_positive_definite`: `{det_M, lower_bound, M22, det_identity_holds, lower_bound_positive, M22_positive}` |
    | `cm_distance_min`, `cm_distance_min_closed_form` | float [m] | closest approach of the centre of mass to the bar (sampled; \|d−e\|/(g(m1+m2))) |
    | `theta2_pi_line_residual` | float | max residual on the line θ2 = π, θ1 ∈ [−π, π]: ~0 iff that line consists of equilibria (d = e) |
    | `symmetry_residuals` | object | for each candidate map, e.g. `"(pi + th1, th2)"`, max \|G1\| of the mapped samples (0: equilibria map to equilibria) |
    | `beta` | `{theta2, beta}` | β(θ2) = atan2(e sin θ2, d + e cos θ2), eq. (20) on its valid branch |
    | `beta_slope` | `{numeric, closed_form, memo}` | β′(0): central difference, e/(d+e), l2 m2/(l1 m1 + (l1+l2) m2) |
    | `beta_fit` | object | `alpha1`, `alpha3`, `alpha5`: odd quintic continuous least-squares fit of β on `range` = [−R, R]; `method`, `max_abs_error` on the range, `range_source`, and `search` |
    | `beta_fit.search` | object | `target` (the listing's 0.4397, 0.00108799, −0.0018839), `best_range` (R whose fit is closest, max relative error), `coefficients`, `rel_errors`, `max_rel_error`, `scan` |
    | `beta_curves` | object | on the grid of `beta` (`theta2`): `tangent` = β′(0) θ2, `fit` = α1 θ2 + α3 θ2³ + α5 θ2⁵ of `beta_fit`, `fit_minus_beta`, `listing` = the same polynomial with `beta_fit.search.target`, `listing_minus_beta` [rad] (Fig. 15) |
    | `poses` | object | Fig. 2: seven poses on the inverted component, `theta2` evenly spaced on [−2.4, 2.4], `theta1` = −β(θ2); `hip`, `tip`, `centre_of_mass`: 2 × 7 positions [m] (row 0 horizontal, toward +x; row 1 height above the bar), p1 = l1 (sin θ1, cos θ1), p2 = p1 + l2 (sin(θ1+θ2), cos(θ1+θ2)) |

    `beta_fit.range` is `fit_range` if given; else for d = e the whole circle (β = θ2/2 exactly, every range
    gives (1/2, 0, 0)); else `search.best_range`. For the UCB set R = 2.541382 (145.6°) reproduces the
    listing's coefficients to a relative error of 1.7e-4 (alpha1 to 3.6e-5).

    Claims (all `memo` unless marked): `equilibrium.model_M_positive_definite`, `model_eq1_M`, `model_eq2_C`,
    `model_eq3_G` (printed eqs. (1)–(3) vs the Lagrangian; eq. (3) disagrees), `equations` (printed u0 and
    equilibrium condition, judged from `printed_equations`: both wrong), `connected_iff_d_eq_e` (judged from
    `components.count`: 1 for balanced, 2 for UCB), `symmetry` (the printed (π ± θ1, π ± θ2) maps are wrong,
    from `symmetry_residuals`), `theta1_gap` (from `theta1_coverage`: UCB has a gap, balanced none),
    `theta1_range_closed_form` (check), `beta_eq20`, `x2_section42` (printed x2 lacks the arcsin),
    `beta_slope`, `beta_linear_fig15` (Fig. 15: max \|β − β′(0)θ2\| on \|θ2\| ≤ π/2 within 0.05 rad: UCB
    0.0234, balanced 0), and `balanced_set` + `beta_linear_balanced` (d = e) or `beta_fit_listing` (d ≠ e).

    Example: `acrobotctl equilibrium --params ucb --json | jq '.theta1_range'`.
    """

    STAGE: ClassVar[str] = "equilibrium"
    SUMMARY: ClassVar[str] = "The equilibrium manifold and the balancing coordinates"
    balanced_lines: Any
    beta: Any
    beta_curves: Any
    beta_eq20_max_diff: Any
    beta_fit: Any
    beta_linear: Any
    beta_slope: Any
    cm_distance_min: Any
    cm_distance_min_closed_form: Any
    coefficients: Any
    components: Any
    connected: Any
    d_equals_e: Any
    hanging: Any
    inverted: Any
    model_equations: Any
    poses: Any
    printed_equations: Any
    residual: Any
    residual_max: Any
    symmetry_residuals: Any
    theta1_coverage: Any
    theta1_gap: Any
    theta1_range: Any
    theta1_range_closed_form: Any
    theta2_pi_line: Any
    theta2_pi_line_residual: Any
    x2_section42_max_diff: Any


@dataclass(frozen=True)
class Linearization(Artifact):
    r"""Artifact of stage `controllability` (memo §3.1, eq. (5), Fig. 6)

    Every artifact also has `meta` and `claims` (see `equilibrium.md`). Upstream: `equilibrium` with the
    configuration's `equilibrium` options (the inverted manifold samples). No options.

    | key | type | meaning |
    |---|---|---|
    | `point` | object | the upright operating point θ = θ̇ = 0, u0 = 0 |
    | `A`, `b` | 4×4, 4 floats | Jacobian linearization A = ∂(f + g u)/∂x, b = g at `point` |
    | `A_exact`, `b_exact` | strings | the same as exact rationals (e.g. `"-20"`, `"-3/4"`) |
    | `A_symbolic`, `b_symbolic` | strings | symbolic in l1, l2, m1, m2, g (sympy syntax) |
    | `A_with_printed_eq3` | 4×4 floats | what A would be with the printed eq. (3) (G2 = +e sin): contradicts the printed A |
    | `ctrb_det` | float | det [b, Ab, A²b, A³b] at `point` |
    | `ctrb_det_exact`, `ctrb_det_symbolic` | string | exact rational; closed form (= −g²/(l1⁶ l2⁴ m1² m2²)) |
    | `transfer_function` | object | θ1/τ: `num`, `den` (coefficients, highest power first, `den` monic, no leading zeros in `num`), `zeros`, `poles` (lists of `{re, im}`, sorted), `gain` (leading coefficient of `num`: the high-frequency gain), `num_exact`, `den_exact`, `string`, `input`, `output` |
    | `transfer_function_theta2` | object | θ2/τ, same layout |
    | `open_loop_unstable` | bool | a pole with positive real part |
    | `gravity_free` | object | with g = 0: `Ab` (strings), `Ab_is_zero`, `A2b_is_zero`, `A3b_is_zero`, `rank`, `det` |
    | `manifold` | `{theta2, theta1, det, method}` | ctrb determinant of the linearization A = ∂f/∂x + u_e ∂g/∂x, b = g at each sample of this set's inverted manifold (θ1 = −β(θ2), from the equilibrium artifact) (Fig. 6) |
    | `det_zeros_theta2` | list of float | where `manifold.det` vanishes (sign change refined by Brent, or a refined local minimum of \|det\| below 1e-9 · max \|det\|) |
    | `det_at_theta2_pm_pi_rel` | 2 floats | \|det\| at θ2 = −π and +π over max \|det\| on the manifold |
    | `manifold_listing` | `{theta2, det, det_zeros_theta2, g, g_listing, det_with_listing_g, rel_diff_to_manifold, method}` | what linearize.m computes: θ1 → −θ2/2 (the *balanced* manifold) for every set and ∂f/∂x without the trim term; `det` with Table 1's `g`, `det_with_listing_g` with acrobot.m's (`g_listing`: 10 for balance[], 0.98 for real[]; 100× smaller for UCB); `rel_diff_to_manifold` = max \|det − manifold.det\| / max \|manifold.det\| |
    | `printed_A_b` | object | `A_symbolic_equals_printed`, `b_symbolic_equals_printed` (bool, sympy), `A_printed_numeric`, `b_printed_numeric`, `A_max_abs_diff`, `b_max_abs_diff` |
    | `transfer_function_memo` | `{num, den}` | balanced only: the printed θ1/τ, monic denominator |
    | `zero_dynamics` | `{theta1, theta2}` | for y = θ1 and y = θ2 at the upright point: `relative_degree`, `markov` (c Aᵏ b), `eigenvalues` (of A_cl = A − b c Aʳ/(c Aʳ⁻¹ b) on ker[c; …; c Aʳ⁻¹]: the zero dynamics), `closed_loop_poles`, `method` |
    | `hanging_manifold` | `{theta2, theta1, det, det_zeros_theta2, method}` | the same determinant on the hanging component θ1 = π − β(θ2) |
    | `theta2_pi_line` | `{theta1, is_equilibrium, det}` | the line θ2 = π (samples of the equilibrium artifact) and det W there (with its trim) |
    | `controllable_equilibria` | object | components of E (equilibria with \|det\| > 1e-9 · `det_scale`) counted on the samples: `count`, `sizes`, `curves`, `uncontrollable_theta2` `{inverted, hanging}`, `line_equilibria`, `line_controllable`, `line_max_abs_det`, `det_zero_rel`, `det_scale`, `method` |
    | `DF_rank` | object | Theorem 2: σ_min/σ_max of [A, b] (4×5): `inverted_sigma_ratio`, `hanging_sigma_ratio` (per sample), `min_ratio_on_E`, `min_ratio_off_E` (null if every sample is in E), `rank_tol` |
    | `lemma1` | object | Lemma 1: `max_sin_principal_angle` `{"j=2", "j=3", "j=4"}` between span{b, …, A^(j−2) b} and span{b, …, Ā^(j−2) b}, `max_rel_difference_last_column`, `trim_functions`, `samples_used`, `tol` |
    | `gravity_scaling` | object | `g`, `g_alt` = g/10, `exponent_min`, `exponent_max` of log10(det(g)/det(g/10)) over `samples` (both curves), `method` |
    | `listing_parameters` | object or null | `table1_column`, `listing_function` (`balance[]` / `real[]`), `table1`, `listing` (the five values each) |

    Note on Fig. 6: the memo's listing evaluates both parameter sets on the balanced manifold; we use each
    set's own manifold. For balanced both give zeros at θ2 = ±π; for UCB the listing's variant vanishes at ±π
    but UCB's own manifold does not (det(±π) = det(0) = −6.19457): on it the linearization is controllable
    everywhere on [−π, π].

    Claims (all `memo` unless marked): `controllability.A_upright`, `b_upright` (agree, symbolic and numeric),
    `controllable_upright`, `gravity_needed` ("Ab is zero if g = 0": A²b is zero, Ab is not), `rhp_zero`,
    `open_loop_unstable`, `obvious_outputs_unstable_zero_dynamics`, `theta1_io_feedback_cancels_rhp_zero`
    (zero dynamics = the zeros ±2√(5/3), one unstable), `theta2_zero_dynamics_unstable` (balanced ±2√2, UCB
    ±3.047), `fig6_method` (linearize.m drops u0 ∂g/∂x and uses the balanced manifold for both sets),
    `transfer_function` (balanced values only: the printed one has the wrong sign), `det_zeros_theta2`
    ("controllable except at θ2 = ±π": true for balanced, not for UCB's own manifold), `hanging_controllable`,
    `E_two_components` ("always two components": UCB 2; balanced 4, because the line θ2 = ±π is controllable
    except where it crosses the curves), `theorem2_DF_full_rank`, `lemma1_equal_spans`, `listing_parameters`
    (acrobot.m's real[] has g = 0.98 for Table 1's 9.8), `det_scales_as_g_squared` (check).

    Example: `acrobotctl controllability --params balanced --json | jq -c '.A[]'`, `jq '.transfer_function.zeros' ...`.
    """

    STAGE: ClassVar[str] = "controllability"
    SUMMARY: ClassVar[str] = "The Jacobian linearization and the controllability determinant"
    A: Any
    A_exact: Any
    A_symbolic: Any
    A_with_printed_eq3: Any
    DF_rank: Any
    b: Any
    b_exact: Any
    b_symbolic: Any
    controllable_equilibria: Any
    ctrb_det: Any
    ctrb_det_exact: Any
    ctrb_det_symbolic: Any
    det_at_theta2_pm_pi_rel: Any
    det_zeros_theta2: Any
    gravity_free: Any
    gravity_scaling: Any
    hanging_manifold: Any
    lemma1: Any
    listing_parameters: Any
    manifold: Any
    manifold_listing: Any
    open_loop_unstable: Any
    point: Any
    printed_A_b: Any
    theta2_pi_line: Any
    transfer_function: Any
    transfer_function_theta2: Any
    zero_dynamics: Any
    transfer_function_memo: Any = ABSENT


@dataclass(frozen=True)
class InvolutivityCheck(Artifact):
    r"""Artifact of stage `exact-check` (memo §3.2, Theorem 1, eq. (8), exact.m)

    Every artifact also has `meta` and `claims` (see `equilibrium.md`). No upstream.

    Options: `points` (list of states x = (θ1, θ2, θ̇1, θ̇2); default (0.1, 0.2, 0.3, 0.4), (0.3, −0.2, 0.1, 0.5),
    (0, 0, 0, 0), (1, −0.5, 0.7, −1.2), (−0.4, 1.1, −2, 0.3)), `dps` (int in [20, 200], default 50),
    `max_expr_chars` (default 20000).

    | key | type | meaning |
    |---|---|---|
    | `route` | string | how it was computed: unsimplified symbolic brackets, lambdified (CSE) for mpmath, evaluated with `dps` and `dps + 30` digits |
    | `bracket_convention` | string | `[a, b] = (db/dx) a - (da/dx) b;  ad_f g = [f, g], ...` |
    | `state_names` | list | order of the state |
    | `fields` | object | `g`, `ad_f g`, `ad_f^2 g`: `{expr, chars, omitted}`; `expr` is the unsimplified sympy string (list of 4 components), `null` when longer than `max_expr_chars` |
    | `brackets` | object | `d1`, `d2`, `d3`: `{bracket, expr, chars, omitted}` with `bracket` = `[g, ad_f g]`, `[ad_f g, ad_f^2 g]`, `[g, ad_f^2 g]` (exact.m's order) |
    | `determinants` | object | `d1`, `d2`, `d3`: the determinant each label stands for, det [g, ad_f g, ad_f² g, B] |
    | `pairs` | object | `d1`: [0, 1] etc.: indices k of the ad_f^k g in each bracket |
    | `points` | list | per state: `x`; `d1`, `d2`, `d3` (float); `dN_rel` (d divided by the product of the column norms, in [−1, 1]); `dN_rel_high_precision`; `dN_digits` (30 digits); `dN_projection` `{coefficients, residual_rel}` (least squares of B on Δ; residual 0 iff B ∈ Δ); `verdict` (`zero`/`nonzero` per d); `rank_det`, `rank_det_rel`, `full_rank` (condition (i)); `fields` and `brackets` evaluated (floats) |
    | `nonzero` | object | per d: nonzero at some point |
    | `rank_condition_holds` | bool | condition (i) at every point |
    | `linearizable` | bool | input/state linearizable by the test (rank holds and every d vanishes at every point) |
    | `evidence` | string | the reasoning behind `linearizable` |
    | `dps` | int | working precision |
    | `ad_chain_at_equilibria` | object | ad^j g at equilibria (θ2 ∈ (−2.5, −1.2, 0, 0.6, 2.2) on both components) against (−A)^j b: `points` (per point `component`, `x`, `u0`, `untrimmed_rel_diff`, `frozen_trim_rel_diff`, `trim_function_rel_diff` (j = 0..3), `untrimmed_det_rel_diff`, `untrimmed_span_sin` (k = 1..3), `g_adfg_off_g_rel`, `j2_formula_rel_residual`), `max_rel_diff` `{untrimmed, frozen_trim, trim_function}` (per j), `untrimmed_det_rel_diff_max`, `untrimmed_span_sin_max`, `g_adfg_off_g_rel_max`, `j2_formula_rel_residual_max`, `tol`, `trim_function`, `method`. Drifts: untrimmed f; f + g u0 (frozen trim, against A = Df + u0 Dg); f + g u_c(x), u_c = −e sin(θ1+θ2) (against Ā = A + b ∂u_c/∂x) |

    "zero" means \|d_rel\| < 10^−(dps−10) at both precisions. Result for both parameter sets: d1 = d3 = 0
    ([g, ad_f g] is a multiple of g; [g, ad_f² g] ∈ Δ) and d2 ≠ 0 (except at the origin): not linearizable.

    Claims: `exact-check.second_bracket_determinant` (memo: the determinant with the second expression of
    (8), [g, ad_f² g], is nonzero; it is zero; the nonzero one is d2 with [ad_f g, ad_f² g], exact.m's
    second determinant), `not_linearizable` (agrees), `first_bracket_in_delta` (check: d1 = 0; not printed);
    zero/nonzero is re-derived by `judge` from `dN_rel` and `dN_rel_high_precision` (\|·\| < 10^−(dps−10) at
    both), not read from `verdict`. `ad_chain_trimmed` (memo, §4.3: ad_f̄^j g(x_e) = (−Ā)^j b; agrees),
    `condition_i_agrees_with_linearization` (memo, §3.2: det and nested spans of the untrimmed chain equal
    those of W; agrees, although the columns equal (−A)^j b only for j ≤ 1 without the trim),
    `untrimmed_ad_chain_formula` (check: ad_f² g(x0) = A²b − u0 [g, ad_f g](x0), [g, ad_f g] ∥ g).

    Example: `acrobotctl exact-check --params ucb --json | jq '.points[] | {x, d2}'`.
    """

    STAGE: ClassVar[str] = "exact-check"
    SUMMARY: ClassVar[str] = "The involutivity check for exact linearization"
    ad_chain_at_equilibria: Any
    bracket_convention: Any
    brackets: Any
    determinants: Any
    dps: Any
    evidence: Any
    fields: Any
    linearizable: Any
    nonzero: Any
    pairs: Any
    points: Any
    rank_condition_holds: Any
    route: Any
    state_names: Any


@dataclass(frozen=True)
class OutputFunction(Artifact):
    r"""Artifact of stage `output` (memo §4.3, output.m)

    Every artifact also has `meta` (stage, key, inputs, options, package version, seconds,
    content_sha256) and `claims` (list of `{id, memo, computed, agrees, note, where, tolerance, affects, kind, basis}`).

    | key | type | meaning |
    |---|---|---|
    | `x1` | list of float | samples of x1 = theta2 on [-pi, pi] (option `samples`, default 361) |
    | `c` | list of `[1, c2, c3, c4]` or `null` | left null vector of [b, Ab, A^2 b] at (x1, 0, 0, 0), normalized c1 = 1 (SVD); `null` where the linearization is uncontrollable |
    | `singular_x1` | list of float | samples where `c` is `null` |
    | `h` | string | the output function with beta's closed form substituted (sympy syntax), e.g. `x1 + x2*(4*cos(x1) + 6)` |
    | `h_latex` | string | the same in LaTeX |
    | `h_abstract_beta` | string | h with beta(x1) kept abstract (what the controllers differentiate) |
    | `coefficients` | object | `c2`, `c3`, `c4` as strings (closed forms) |
    | `method`, `coordinates` | string | how it was computed; the coordinates h is written in |
    | `symbolic_vs_svd_max_diff` | float | max \|c_symbolic − c_svd\| over the controllable samples |
    | `controllable_samples` | int | samples where `c` is not `null` |
    | `c1_unit_null_vector` | list of float or `null` | first component of the *unit* null vector (Lemma 2) |
    | `c1_min_abs` | float | min \|c1\| of the unit null vector |
    | `relative_degree_ok` | list of bool | c Aⁱ b = 0 (i < 3) and c A³ b ≠ 0 at each sample (false where uncontrollable) |
    | `c3_is_zero`, `c4_is_zero` | bool | the velocity coefficients vanish identically (sympy) |
    | `eq14_printed` | object | eq. (14) read literally, null vector of [b(x1), A(x1) b0, A(x1)² b(x1)] with b0 = b(0): `c` (per sample), `max_abs_diff_c` (vs `c`), `at_x1`, `c_at_worst`, `c_output_m_at_worst`, `max_abs_cAb_rel` (\|c_printed A b\| / \|c A³ b\|), `method` |
    | `h_memo`, `h_equals_memo` | string, bool | balanced only: the printed h and whether simplify(h − printed) = 0 |

    Claims (see `equilibrium.md` for `kind` and `basis`): `output.symbolic_vs_svd` (check), `lemma2_c1_nonzero`,
    `relative_degree`, `velocity_coefficients_vanish`, `eq14_b0_typo` (memo, erratum: eq. (14) prints A(x1) b0
    where the construction and output.m use A(x1) b(x1); read literally it changes c by up to 8 (balanced) /
    12 (UCB) and breaks relative degree 4), `h_balanced` (balanced only).
    """

    STAGE: ClassVar[str] = "output"
    SUMMARY: ClassVar[str] = "The artificial output function h"
    c: Any
    c1_min_abs: Any
    c1_unit_null_vector: Any
    c3_is_zero: Any
    c4_is_zero: Any
    coefficients: Any
    controllable_samples: Any
    coordinates: Any
    eq14_printed: Any
    h: Any
    h_abstract_beta: Any
    h_latex: Any
    method: Any
    relative_degree_ok: Any
    singular_x1: Any
    symbolic_vs_svd_max_diff: Any
    x1: Any
    h_equals_memo: Any = ABSENT
    h_memo: Any = ABSENT


@dataclass(frozen=True)
class ControllerSet(Artifact):
    r"""Artifact of stage `synthesize` (memo §4.4 and §5; linear.m, schedule.m, approximate.m)

    Every artifact also has `meta` (stage, key, inputs, options, package version, seconds,
    content_sha256) and `claims` (list of `{id, memo, computed, agrees, note, where, tolerance, affects, kind,
    basis}`; `kind` is `memo` for a result the memo prints or states, `check` for an internal check; `basis`
    lists the data paths the verdict is judged from).
    Upstream: `output` (the h of §4.3). Option: `poles` (`--poles`, default `-3.5,-3.5,-3.5,-3.5`;
    four poles with negative real part, complex ones in conjugate pairs, e.g. `-2+1j,-2-1j,-3,-4`).

    | key | type | meaning |
    |---|---|---|
    | `poles` | list of `[re, im]` | the requested closed-loop poles, sorted |
    | `characteristic_polynomial` | list of 5 float | `[1, alpha_3, alpha_2, alpha_1, alpha_0]` of prod (s - p), eq. (18) |
    | `gains` | object | `K1 = alpha_0`, `K2 = alpha_1`, `K3 = alpha_2`, `K4 = alpha_3` (listings: `v = h5 - K . (z - h)`; default 150.0625, 171.5, 73.5, 14) |
    | `controllers` | object | one entry per controller: `linear`, `schedule`, `nonlinear`, `nonlinear-listing`, and the baseline `lqr` (below) |
    | `controller_names` | list of string | the memo's four in canonical order (what `--controller all` runs) |
    | `output` | string | h(x) in balancing coordinates, beta(x1) abstract |
    | `linearization` | object | `A0` (4 x 4), `b0` (4), `c0` (4): the upright-point linearization in original coordinates used by `linear`; `c0_A0_3_b0` = c0 A0^3 b0 |
    | `beta` | object | `used` (statement) and `memo_fit_comparison`: `max_abs_beta_minus_fit`, `max_abs_dbeta_minus_dfit` on `range` = [-pi/2, pi/2], `slope_at_0_exact`, `slope_at_0_fit`, `fit` (the listings' alpha1, alpha3, alpha5) |
    | `codegen` | object | `interface`, `ref_fields` = `[amplitude, omega, offset, K1, K2, K3, K4]`, `lg_min` (1e-9), `state` |
    | `check_x1` | list of float | the equilibria x_e(x1) (0, 0.5, 1) where the closed-loop poles are measured |
    | `input_appears` | object | `schedule`, `nonlinear`, `nonlinear-listing`: max \|L_g phi_i\|, i = 1..3, over 64 seeded states (`sample`); zero when the input never appears before phi4 (end of §4.4) |
    | `readings_difference` | object | `median_abs_difference`, `median_abs_u`, `max_abs_difference`, `relative`: \|u_nonlinear - u_nonlinear-listing\| over 64 seeded states (`states`) |
    | `listing_printed` | object | approximate.m with `by` as printed (= `ay`): `charpoly_error` of its closed loop at the upright point, `eigenvalues`, `ay_upright` |
    | `velocity_position_terms` | object | `schedule`, `nonlinear`: max \|d^2 phi_i / dx2 dx_j\| (i = 2..4, j = 3, 4) at x_e(x1), x1 in `check_x1` (zero when every second-order term was dropped; non-zero when terms such as x3 sin x2 are kept) |
    | `Lg_phi4_upright` | object | L_g phi4 at x = 0 per balancing-coordinate controller |
    | `linear_effective_gain` | object | at each `check_x1`: `gain_ratio` = c0 A0^3 g(x_e(x1)) / (c0 A0^3 b0) (the linear controller's input gain there relative to its design) and `slowest_pole` (largest real part of its closed loop at x_e(x1)); `profile`: `x1` (101 points on [-2.5, 2.5]) and `gain_ratio` there |

    Per controller (`controllers.<name>`):

    | key | type | meaning |
    |---|---|---|
    | `coordinates` | string | `balancing` (x1 = theta2, x2 = theta1 + beta(theta2), x3 = x1', x4 = x2'; beta(x1) abstract, `Derivative(beta(x1), x1)` etc.) or `original` (theta1, theta2, theta1dot, theta2dot; `linear`) |
    | `reading` | string | which listing / text the controller follows |
    | `phi1` ... `phi4` | string | the coordinates xi = phi(x) (sympy syntax) |
    | `Lf_phi4`, `Lg_phi4` | string | the terms of the law (17), w.r.t. the UNTRIMMED drift f (u, not v, in (17)) |
    | `drops` | string | plain statement of the terms this controller neglects |
    | `lg_phi4_nearest_zero` | object | `min_abs_x2`, `at_x1`: the smallest \|x2\| (scan \|x1\| <= 1, \|x2\| <= 1) where L_g phi4 = 0, null if none (the law (17) is singular there) |
    | `charpoly_error` | float | worst relative error of the closed-loop characteristic polynomial over `closed_loop_checks` (the upright point only for `linear`) |
    | `lg_phi4_on_manifold` | object | L_g phi4 at x_e(x1) for x1 in `x1_range` = [-3, 3] (`points`): `min_abs`, `sign_changes`, `at_upright` |
    | `closed_loop_checks` | list | at each `check_x1`: `x1`, `offset` (= h(x_e)), `equilibrium_residual` (max abs rhs(x_e)), `charpoly` and `eigenvalues` (`[re, im]`) of the numerical closed-loop Jacobian (reference at rest) |
    | `source` | string | generated Python module (math functions only; also compiles under numba); documentation only, never executed |
    | `source_sha256` | string | hash of `source` |
    | `gains` | object | `lqr` only: its K1..K4 in the law (17) (the other controllers use the top-level `gains`) |
    | `lqr` | object | `lqr` only: `Q`, `R` (options), `K` (u = -K x, state order theta1, theta2, theta1dot, theta2dot, as Drake and python-control), `P` (Riccati solution), `riccati_residual` (relative), `eigenvalues` of A0 - b0 K (`[re, im]`), `characteristic_polynomial` |

    The controllers:

    * `linear` (linear.m): z = (c0 x, c0 A0 x, c0 A0^2 x, c0 A0^3 x), u = (-c0 A0^4 x + v)/(c0 A0^3 b0); no trim.
    * `schedule` (schedule.m): every phi_i, L_f phi4, L_g phi4 truncated to first order in (x2, x3, x4), exact in x1.
    * `nonlinear` (approximate.m read with §5's text): phi2..phi4 by approximate.m's `horule` after `Expand`
      (every polynomial monomial of degree >= 2 in (x2, x3, x4) dropped, x2 x3 included; x2 inside sin/cos is not
      a monomial, so x3 sin x2 is kept, the text's example), with the untrimmed drift f as in the listing (the
      input never appears before phi4); L_f phi4 and L_g phi4 exact ("*all* nonlinearities are kept").
    * `nonlinear-listing` (approximate.m as printed): the same phi; `horule` also on `ay` and `by`; `by`
      corrected to L_f phi4 (the listing computes `LieD[gy, phi4]`, i.e. `ay` again). No memo claim is judged
      on it.
    * `lqr` (not in the memo; `--controller lqr`): the LQR gain of the upright linearization for the options `Q`
      (default I) and `R` (default 1), tracking through the same output: u = u_d - K (x - x_d) with
      x_d = T^-1 (y_d, .., y_d^(3)), T the rows c0 A0^k. That law is the linear controller's (17) with K1..K4 the
      coefficients of det(sI - (A0 - b0 K)), so its code is the linear controller's (derivation:
      `acrobotctl.model.controllers.lqr_design`).

    No text read from a results folder is ever executed: the artifact's hashes are unkeyed, so anyone who can
    write the folder could rewrite `source` and fix them up. What `simulate` and `roa` run is regenerated from
    the parameters: `acrobotctl.stages.controller.closed_loop_source(params, name)` returns the text (from an
    in-process memo, else from a private code cache, else by derivation, tens of seconds), and
    `load_closed_loop(params, name, jit=False)` an exec'd namespace. The code cache lives in
    `$ACROBOTCTL_CODE_CACHE`, else `$XDG_CACHE_HOME/acrobotctl/closed-loop` (`~/.cache/...`): a 0700 folder of
    0600 files named by the hash of everything the text is derived from (parameters, controller, the
    package version, the source of the model modules that derive and print it), written only by
    the derivation; an entry or folder that anyone else can write, or whose text does not match its recorded
    hash, is not used (the text is derived again). The same folder keeps, as JSON data that is never executed,
    the part of this artifact that does not depend on the poles or Q, R (h, phi1..phi4 as text, the upright
    linearization, where L_g phi4 vanishes, the linear controller's gain ratios), so a synthesize for new poles
    does not repeat the sympy derivation (`acrobotctl.stages.controller.design_data`). The module's interface:

    ```python
    def control(t, x, ref) -> float   # x = (theta1, theta2, theta1dot, theta2dot); ref = (amplitude, omega, offset, K1, K2, K3, K4)
    def output(x) -> float            # y = h(x), the same for every controller
    def rhs(t, x, ref, out) -> None   # closed-loop x' (plant f + g u in original coordinates) into out[0..3]
    def coordinates(x) -> tuple       # (phi1, phi2, phi3, phi4, Lf_phi4, Lg_phi4): the controller's xi and the terms of (17)
    ```

    `control` returns NaN where |L_g phi4| < `lg_min`, so `rhs` gives NaN (a diverged run) instead of raising.

    Claims (memo): `synthesize.gains`, `synthesize.linear_no_trim`, `synthesize.input_never_appears`,
    `synthesize.section5_truncations`, `synthesize.nonlinear_text_vs_listing`, `synthesize.listing_by`, `synthesize.beta_exact_vs_fit`,
    `synthesize.lg_phi4_nonzero_on_manifold`, `synthesize.linear_reduced_gain`. Checks:
    `synthesize.poles.<controller>`, `synthesize.lqr`, `synthesize.Lg_phi4_upright`.

    ```sh
    acrobotctl synthesize --params ucb --json | jq .gains
    acrobotctl synthesize --params ucb --json | jq -r '.controllers.schedule.source' > schedule_closed_loop.py
    ```
    """

    STAGE: ClassVar[str] = "synthesize"
    SUMMARY: ClassVar[str] = "The linear, gain-scheduled and approximate-linearization controllers"
    Lg_phi4_upright: Any
    beta: Any
    characteristic_polynomial: Any
    check_x1: Any
    codegen: Any
    controller_names: Any
    controllers: Any
    gains: Any
    input_appears: Any
    linear_effective_gain: Any
    linearization: Any
    listing_printed: Any
    output: Any
    poles: Any
    readings_difference: Any
    velocity_position_terms: Any

    def gains_for(self, controller: str) -> tuple[float, float, float, float]:
        """K1..K4 of the law (17) for one controller: its own (``lqr``) or the poles' (every other).

        Parameters
        ----------
        controller : str
            A name in ``controllers``.

        Returns
        -------
        tuple of 4 float
            (K1, K2, K3, K4), the order of ``codegen.ref_fields[3:]``.
        """
        entry = self.controllers.get(controller) if isinstance(self.controllers, dict) else None
        gains = entry.get("gains", self.gains) if isinstance(entry, dict) else self.gains
        try:
            values = tuple(float(gains[k]) for k in ("K1", "K2", "K3", "K4"))
        except (KeyError, TypeError, ValueError):
            raise StageError(f"synthesize artifact: no gains K1..K4 for controller '{controller}'") from None
        return values


@dataclass(frozen=True)
class Simulation(Artifact):
    r"""Artifact of stage `simulate` (memo §5.1–5.3; stability.m, tracking.m; Figs. 9, 11–13)

    Every artifact also has `meta` and `claims` (see `output.md`). Upstream: `synthesize` (with the same `poles`).

    The variant's label (shown by `status`, recorded in `RESULTS/<set>/index.json`) is `simulate-<scenario>`
    (`stability`, `tracking`; for ucb also `tracking-fast`, `tracking-slow`), `simulate-<scenario>-<hash8>` when
    fields of the scenario were changed or the poles differ from the memo's, `simulate-custom-<hash8>` for a run
    given only by `--x0 --amplitude --omega --offset --t-final --dt`; `-<controller>[+<controller>...]` is
    appended when not all controllers were run. Options (`acrobotctl.options.SimulateOptions`): unset scenario
    fields come from the scenario of the parameter file; `poles` is the configuration's `synthesize.poles`
    and `modified` says whether anything differs from the memo's run (the key hashes the resolved numbers).

    | key | type | meaning |
    |---|---|---|
    | `scenario`, `scenario_modified` | string, bool | the scenario and whether its fields were changed |
    | `description`, `figure` | string | from the parameter file (empty for modified runs) |
    | `x0` | list of 4 float | initial (theta1, theta2, theta1dot, theta2dot) [rad, rad/s] |
    | `amplitude`, `omega`, `offset` | float | reference y_d = amplitude sin(omega t) + offset [rad, rad/s, rad] |
    | `reference`, `output` | string | the reference's formula, and the output h(x) the error is measured on |
    | `t_final`, `dt` | float | run length and output sample step [s] |
    | `integrator` | object | `method` (DOP853), `rtol` (1e-10), `atol` (1e-12), `sampling`, `guard`, `max_steps` |
    | `window` | `[t0, t1]` | metric window [s] (default: second half of the run) |
    | `gains`, `poles` | | copied from `synthesize` |
    | `state`, `state_balancing` | list of string | row names of `x` and `x_balancing` |
    | `controllers` | object | one entry per controller run (below) |
    | `constant_reference` | object | stability scenario only (Corollary 3.1): `y1` (0.3 rad), `t_final` (20 s), `x0`, and per memo controller `runs.<name>`: `status`, `final_error` = \|y - y1\| and `final_speed` = max \|velocity\| at the end, `x_end` (compiled batch integrator, rtol 1e-10) |
    | `fig9_label` | object | stability scenario only: `max_abs_difference` = max over the runs of \|x2 - (theta1 + theta2/2)\| (Fig. 9's axis label against this set's centre-of-mass angle) |
    | `omega_study` | object | tracking scenarios only (Theorem 3, §5.3): `omega` = [1, 0.5, 0.25, 0.125], `t_final` (omega t_final kept), `rms_error.<controller>` (one per omega, window at the same fraction of the run, 1001 samples), `loglog_slope.<controller>` (least squares of log RMS on log omega over omega <= 0.5), `integrator`, `window_fraction` |

    Per controller (`controllers.<name>`):

    | key | type | meaning |
    |---|---|---|
    | `diverged` | bool | `status != "ok"` (a diverged or step-capped run) |
    | `status` | `"ok"`, `"diverged"` or `"step-cap"` | diverged: the guard \|theta1\| >= 3 or \|theta2\| >= 3 (terminal, located inside the step), a non-finite derivative (\|L_g phi4\| < 1e-9) or an integrator failure; step-cap: stopped after `integrator.max_steps` steps before `t_final` (the reason says whether it had converged) |
    | `t_end`, `x_end` | float, list | time and state where the run ended (t_final when ok) |
    | `reason` | string | why it diverged or was stopped (empty when ok) |
    | `t` | list (N) | sample times 0, dt, ... up to t_end [s] |
    | `x` | 4 x N | state in original coordinates [rad, rad, rad/s, rad/s] |
    | `x_balancing` | 4 x N | (x1, x2, x3, x4) = (theta2, theta1 + beta(theta2), rates) (Fig. 9 plots x1, x2) |
    | `u` | N | hip torque [N m] |
    | `y`, `y_d` | N | y = h(x) (§4.3, the same output for every controller) and the reference [rad] |
    | `error` | N | y − y_d [rad] |
    | `positions` | object | `hip`, `tip`: 2 × N positions [m] of the point masses at the samples (row 0 horizontal, toward +x; row 1 height above the bar; the conventions of `poses` in `equilibrium.md`) |
    | `metrics` | object | `rms_error`, `max_error` of y - y_d over `window` (null when diverged), `window`, `samples` |
    | `settling_time` | object | `x1`, `x2`: last time \|x_i\| exceeds 2 % of its largest excursion [s] (null when diverged) |
    | `integral_square_state` | float | integral of x1^2 + x2^2 dt over the run |
    | `max_abs_u` | float | max \|u\| over the samples [N m] |
    | `min_abs_Lg_phi4`, `Lg_phi4_end` | float | min \|L_g phi4\| over the samples, and L_g phi4 at `x_end` (the law (17) divides by it) |
    | `n_steps`, `n_rhs` | int | accepted steps and right-hand-side evaluations |

    Claims (only for unmodified memo scenarios run with the memo's three controllers linear, schedule and
    nonlinear; `nonlinear-listing` is shown, never judged): `simulate.stability.linear_slower` (§5.1: all three
    converge and linear settles last), `simulate.corollary_3_1`, `simulate.fig9_parameter_set` (Fig. 9's label
    against compare.m's header), `simulate.tracking.nonlinear_better` (§5.2: linear RMS >= 1.5 x that of
    schedule and of nonlinear), `simulate.tracking.theorem3_order` (log-log slope >= 1.7),
    `simulate.tracking_fast.improvement_unclear` (§5.3), `simulate.tracking_slow.improvement_more_apparent`
    (§5.3: the linear/nonlinear RMS ratio at omega = 0.25 exceeds that at 0.5); checks
    `simulate.<scenario>.study_matches_run`.

    CSV (`acrobotctl simulate ... --controller NAME --csv`): columns
    `t,theta1,theta2,theta1dot,theta2dot,x1,x2,x3,x4,u,y,y_d,error` (SI units, radians; full precision;
    `nan` for missing values), one row per sample.

    ```sh
    acrobotctl simulate --params balanced --scenario tracking --controller all
    acrobotctl simulate --params balanced --scenario tracking --json | jq '.controllers | map_values(.metrics.rms_error)'
    acrobotctl simulate --params ucb --scenario tracking-slow --controller nonlinear --csv > slow.csv
    ```
    """

    STAGE: ClassVar[str] = "simulate"
    SUMMARY: ClassVar[str] = "One closed-loop scenario run with every controller"
    amplitude: Any
    controllers: Any
    description: Any
    dt: Any
    figure: Any
    gains: Any
    integrator: Any
    offset: Any
    omega: Any
    output: Any
    poles: Any
    reference: Any
    scenario: Any
    scenario_modified: Any
    state: Any
    state_balancing: Any
    t_final: Any
    window: Any
    x0: Any
    constant_reference: Any = ABSENT
    fig9_label: Any = ABSENT
    omega_study: Any = ABSENT


@dataclass(frozen=True)
class RegionOfAttraction(Artifact):
    r"""Artifact of stage `roa` (memo §5.1, §5.4, Fig. 10, attraction.m)

    Every artifact also has `meta` and `claims` (see `equilibrium.md`). Upstream: `synthesize` with the
    configuration's `synthesize` options (its poles). The region of attraction of the upright point x = 0 (reference y_d = 0), slice
    θ̇1 = θ̇2 = 0, for each controller.

    Options (they enter the key): `controllers` (`["all"]`, the memo's four, or a list from `linear`, `schedule`,
    `nonlinear`, `nonlinear-listing`, `lqr`), `method` (`rays`, `grid`, `both`, `montecarlo`), `rtol` (default 1e-8), `atol`
    (default 1e-10), and, only when a grid is computed, `grid` (N, 2..1001, default 101) and `window`
    (`[θ1min, θ1max, θ2min, θ2max]` within ±3, default `[-3, 3, -3, 3]`). The thread count (`--workers`)
    is not an option: it never changes a result.

    | key | type | meaning |
    |---|---|---|
    | `controllers` | list of str | the controllers computed, in this order everywhere below |
    | `rays.angles` | 16 floats | φ_i = (i−1)·2π/16, i = 1..16 [rad] |
    | `rays.directions` | 16 × 2 | (cos φ_i, sin φ_i) in (θ1, θ2); row i+8 is exactly −row i |
    | `rays.radius` | {controller: 16 floats} | attraction.m's bisection result `good` per ray: the largest multiple of 1/128 below the boundary (0.9921875 = 1 − 1/128 when the whole ray up to s = 1 is stable) |
    | `rays.boundary` | {controller: 16 × 2} | radius × direction: the (θ1, θ2) outline plotted in Fig. 10 |
    | `rays.polygon_area` | {controller: float} | area of that 16-gon [rad²] |
    | `rays.capped` | {controller: 16 bools} | radius ≥ s_max − eps: no trial on the ray failed (the bisection never found an unstable scale), so the region reaches at least s_max along it and the radius is only a lower bound |
    | `rays.s_min`, `s_max`, `eps`, `trials_per_ray` | floats, int | 0, 1, 0.01, 8 (the listing's `VectorCheck[..., 0.0, 1.0, 0.01]`) |
    | `grid.theta1`, `grid.theta2` | N floats each | grid axes, end points included; point k and N−1−k are exact mirror images for a symmetric window |
    | `grid.window`, `grid.n` | 4 floats, int | the window and N |
    | `grid.status` | {controller: N × N ints} | `status[c][i][j]` for the initial state (θ1[i], θ2[j], 0, 0): 1 converged, 0 undecided, −1 diverged (`grid.status_codes`) |
    | `grid.area` | {controller: float} | (converged points / N²) × window area [rad²] (`grid.area_rule`) |
    | `grid.counts` | {controller: {converged, undecided, diverged}} | point counts |
    | `grid.symmetric` | {controller: bool} or null | status equal to its x → −x mirror (null for an asymmetric window) |
    | `grid.touches_window_edge` | {controller: bool} | a converged point on the window's border: the region may extend beyond it |
    | `grid.width_along_manifold` | object | `x1` (the grid columns theta2 = x1 in `x1_range` = [-1, 1]), `width.<controller>` (theta1 extent of the converged points in each column, rad) and `max_over_min.<controller>` (null when a column has none) |
    | `runs` | {controller: {trajectories, exits}} | 10 s runs made, and integrator exit reasons (`finished`, `guard`, `nonfinite`, `step-underflow`, `max-steps`) |
    | `criterion` | object | `horizon` 10 s, `guard` 3 (on `guard_states` θ1, θ2), `converged_tol` 1e-3, `max_steps` 5000 (per run), and the text of `converged`, `diverged`, `undecided`, `ray_stable`, `memo` (how attraction.m's own test differs) |
    | `integrator` | object | `method`, `implementation`, `kernel_version`, `rtol`, `atol`, `max_step` (null: unbounded) |
    | `tolerances` | object | `rtol`, `atol`, `converged_tol`, `bisection_eps` |

    With `method: montecarlo` (options `samples`, default 100000, up to 10^7; `box`, half-widths in θ1, θ2 [rad],
    θ̇1, θ̇2 [rad/s], default `[1, 1, 2, 2]`; `seed`, default 0) the artifact has `montecarlo` instead of `rays`
    and `grid`: the 4-D region of attraction (the same 10 s criterion) inside the box.

    | key | type | meaning |
    |---|---|---|
    | `montecarlo.box`, `samples`, `seed`, `sampling` | | the sampling (uniform in the box, numpy `default_rng(seed)`, chunks of 16384; the same states for every controller) |
    | `montecarlo.box_volume` | float | prod (2 box_i) [rad² (rad/s)²] |
    | `montecarlo.counts` | {controller: {converged, undecided, diverged}} | outcomes |
    | `montecarlo.fraction`, `fraction_ci95` | {controller: float}, {controller: [lo, hi]} | converged share and its Wilson 95 % interval |
    | `montecarlo.volume`, `volume_ci95` | {controller: float}, {controller: [lo, hi]} | share × box volume |
    | `montecarlo.ratio` | object | `reference` (`linear` when computed), `value` and `ci95` of volume / the reference's (delta method on the log ratio with the paired covariance), `both_converged` (states converged under both) |
    | `montecarlo.interval_rule` | string | how the intervals are computed |

    Check: `roa.montecarlo.precision` (every controller's 95 % half-width within 10 % of its volume).

    Classification of one 10 s run: **diverged** when |θ1| ≥ 3 or |θ2| ≥ 3 at an accepted step, or the
    integrator fails (non-finite derivative, i.e. a singular control law; step-size underflow);
    **converged** when it does neither and max_i |x_i(10 s)| < 1e-3; **undecided** otherwise, and also
    when the run is stopped at the per-run cap of 5000 steps before 10 s (exit `max-steps`: the step size
    collapsed near a singular control law and the run showed neither outcome). A ray
    trial counts as stable exactly when it converged. attraction.m itself only tests whether the
    simulation was stopped by the guard (`SameQ[result, {}]`); the 1e-3 test is added here.

    Claims (the memo gives no numbers; the readings are stated in each claim's `tolerance` and `note`,
    and `computed` holds the areas and the relative differences to `linear` for every controller, by ray
    polygon and by grid):

    All are judged on the controllers attraction.m compares and Fig. 10 draws, `linear` and `nonlinear`
    (`schedule` and `nonlinear-listing` are reported in `computed` but do not decide), on the ray polygon
    area when rays were computed (Fig. 10 is that outline), else on the grid area:

    - `roa.not_noticeably_different` (§5.1): |area(nonlinear)/area(linear) − 1| <= 10 %;
    - `roa.small_decrease` (§5.4): −20 % < area(nonlinear)/area(linear) − 1 < 0;
    - `roa.two_descriptions` (§5.1 and §5.4 describe the same figure): both readings at once, −10 % <= ... < 0;
    - `roa.uniform_about_manifold` (§5.1, grid only): max/min width across the manifold <= 2 for x1 in [−1, 1].

    Every claim has `kind` (`memo`) and `basis` (the areas, or the width ratios, it is judged from).

    Examples:

    ```sh
    acrobotctl roa --params balanced --json | jq -c '.rays.radius.linear'
    acrobotctl roa --params balanced --json | jq '.grid.area'
    acrobotctl roa --params balanced --json | jq '.claims[] | {id, agrees, rel: .computed["ray polygon area"].relative_to_linear}'
    ```
    """

    STAGE: ClassVar[str] = "roa"
    SUMMARY: ClassVar[str] = "The region of attraction of the upright point"
    controllers: Any
    criterion: Any
    integrator: Any
    runs: Any
    tolerances: Any
    grid: Any = ABSENT
    rays: Any = ABSENT
    montecarlo: Any = ABSENT


ARTIFACTS: dict[str, type[Artifact]] = {
    cls.STAGE: cls
    for cls in (
        EquilibriumManifold,
        Linearization,
        InvolutivityCheck,
        OutputFunction,
        ControllerSet,
        Simulation,
        RegionOfAttraction,
    )
}


def document(cls: type[Artifact]) -> str:
    """The Markdown page of one artifact class (its docstring, first line as the title).

    Parameters
    ----------
    cls : type
        An artifact class (a value of :data:`ARTIFACTS`).

    Returns
    -------
    str
        The page: the title, a note that it is generated, then the rest of the docstring dedented.
    """
    import inspect

    title, _, body = (cls.__doc__ or "").partition("\n")
    return (
        f"# {title.strip()}\n\n<!-- generated from acrobotctl.artifact_types.{cls.__name__}: edit the docstring, "
        f"then run python -m acrobotctl.artifact_types docs/artifacts -->\n\n" + inspect.cleandoc(body) + "\n"
    )


def write_docs(folder: Path) -> list[Path]:
    """Write ``<stage>.md`` for every artifact class into ``folder``.

    Parameters
    ----------
    folder : Path
        The folder to write into (created if missing); existing pages are overwritten.

    Returns
    -------
    list of Path
        The pages written, in the order of :data:`ARTIFACTS`.
    """
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for stage, cls in ARTIFACTS.items():
        path = folder / f"{stage}.md"
        path.write_text(document(cls), encoding="utf-8")
        written.append(path)
    return written


if __name__ == "__main__":
    for p in write_docs(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/artifacts")):
        print(p)
