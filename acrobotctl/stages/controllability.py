r"""Stage 'controllability': Jacobian linearization at the upright point, the transfer function
theta1/tau, and the controllability determinant along the inverted equilibrium manifold
(Section 3.1, eq. (5), Fig. 6).

Method
------
* ``A = d(f + g u)/dx`` and ``b = g`` at (x0, u0) (Section 3.1), computed exactly with sympy
  from the model (parameters as rationals), and once more with *symbolic* l1, l2, m1, m2, g
  to compare with the memo's printed A and b entry by entry (``sympy.simplify(diff) == 0``).
  At the upright point u0 = 0, so the trim term u0 dg/dx vanishes there.
* Transfer function from the hip torque to theta1: c (sI - A)^{-1} b with c = (1, 0, 0, 0),
  numerator from the adjugate and denominator det(sI - A) (monic), exact, highest power first.
* Along the inverted manifold (theta1 = -beta(theta2), rates 0, trim u_e = -e sin(th1 + th2),
  taken from the equilibrium artifact) the linearization keeps the trim term:
  A(x_e) = df/dx + u_e dg/dx. The memo's listing linearize.m instead substitutes
  theta1 -> -theta2/2 (the *balanced* manifold) for both parameter sets and drops u_e dg/dx;
  that variant is reported as ``manifold_listing`` so the difference is visible. For the UCB
  set the two disagree qualitatively: on UCB's own manifold the determinant does not vanish
  at theta2 = +-pi.
"""

from __future__ import annotations

import math

import numpy as np

from acrobotctl.artifacts import Claim, StageResult
from acrobotctl.config import Params
from acrobotctl.errors import ConfigError, StageError

STAGE_VERSION = 1

EQUILIBRIUM_OPTIONS = {"samples": 361}  # the equilibrium stage's defaults: one shared artifact
# Table 1, balanced column: the printed transfer function is for these values only.
TABLE1_BALANCED = {"l1": 0.5, "l2": 1.0, "m1": 8.0, "m2": 8.0, "g": 10.0}
DET_ZERO_REL = 1e-9  # |det| below this fraction of max |det| on the manifold counts as a zero
SYMBOLIC_NOTE = "symbolic in l1, l2, m1, m2, g (sympy.simplify of the difference)"


def normalize_options(options: dict) -> dict:
    if options:
        keys = ", ".join(sorted(options))
        raise ConfigError(f"controllability: unknown option(s) {keys} (this stage takes none)")
    return {}


def upstream(options: dict) -> dict:
    return {"equilibrium": ("equilibrium", dict(EQUILIBRIUM_OPTIONS))}


# ------------------------------------------------------------------ memo's printed results

def printed_A_b():
    """The A and b printed in Section 3.1 (symbolic in l1, l2, m1, m2, g)."""
    import sympy as sp

    from acrobotctl.model.acrobot import grav as g, l1, l2, m1, m2

    A = sp.Matrix([
        [0, 0, 1, 0],
        [0, 0, 0, 1],
        [g / l1, -g * m2 / (l1 * m1), 0, 0],
        [-g / l1, g * (l1 * m1 + l1 * m2 + l2 * m2) / (l1 * l2 * m1), 0, 0],
    ])
    b = sp.Matrix([0, 0, -(l1 + l2) / (l1**2 * l2 * m1), (l1**2 * m1 + (l1 + l2) ** 2 * m2) / (l1**2 * l2**2 * m1 * m2)])
    return A, b


def printed_transfer_function():
    """The memo's theta1/tau for the balanced values: 3 (s + 2 sqrt(5/3))(s - 2 sqrt(5/3)) / (4 (s^4 - 60 s^2 + 400))."""
    import sympy as sp

    s = sp.Symbol("s")
    r = 2 * sp.sqrt(sp.Rational(5, 3))
    return s, sp.expand(3 * (s + r) * (s - r)) / (4 * (s**4 - 60 * s**2 + 400))


# ------------------------------------------------------------------ computations

def symbolic_upright_linearization():
    """A, b at theta = thetadot = 0, u0 = 0 with symbolic parameters (from the Lagrangian M, C, G)."""
    import sympy as sp

    from acrobotctl.model.acrobot import lagrangian_terms, tau, theta1, theta1dot, theta2, theta2dot
    from acrobotctl.model.system import ControlAffineSystem

    M, C, G = lagrangian_terms()
    qd = sp.Matrix([theta1dot, theta2dot])
    Minv = M.adjugate() / M.det()
    accel = -Minv * (C * qd + G)
    accel_u = Minv * sp.Matrix([0, 1])
    system = ControlAffineSystem(states=(theta1, theta2, theta1dot, theta2dot),
                                 f=sp.Matrix([theta1dot, theta2dot, accel[0], accel[1]]),
                                 g=sp.Matrix([0, 0, accel_u[0], accel_u[1]]), u=tau, state_names=())
    origin = {theta1: 0, theta2: 0, theta1dot: 0, theta2dot: 0}
    A, b = system.jacobian_linearization(origin, 0)
    return sp.simplify(A), sp.simplify(b)


def transfer_function(A, b, c):
    """c (sI - A)^{-1} b for exact sympy A, b, c: (num coeffs, den coeffs), den monic, highest power first."""
    import sympy as sp

    s = sp.Symbol("s")
    n = A.shape[0]
    sI_A = s * sp.eye(n) - A
    den = sp.Poly(sp.expand(sI_A.det()), s)
    num = sp.Poly(sp.expand((c * sI_A.adjugate() * b)[0, 0]), s)
    lead = den.LC()
    return [sp.nsimplify(v / lead) for v in num.all_coeffs()], [sp.nsimplify(v / lead) for v in den.all_coeffs()]


def _roots(coeffs: list[float]) -> list[dict]:
    coeffs = np.trim_zeros(np.asarray(coeffs, dtype=float), "f")
    roots = np.roots(coeffs) if coeffs.size > 1 else np.array([])
    roots = sorted(roots, key=lambda z: (round(z.real, 12), round(z.imag, 12)))
    return [{"re": float(z.real), "im": float(z.imag)} for z in roots]


def find_det_zeros(theta2: np.ndarray, det: np.ndarray, det_fn) -> list[float]:
    """Zeros of det(theta2): sign changes (Brent) and local minima of |det| below DET_ZERO_REL * max |det|."""
    from scipy.optimize import brentq, minimize_scalar

    scale = float(np.max(np.abs(det))) or 1.0
    zeros = []
    for i in range(len(theta2) - 1):
        if det[i] == 0 or np.sign(det[i]) * np.sign(det[i + 1]) < 0:
            zeros.append(float(theta2[i]) if det[i] == 0 else brentq(det_fn, theta2[i], theta2[i + 1], xtol=1e-14))
    mag = np.abs(det)
    for i in range(len(theta2)):
        left = mag[i - 1] if i > 0 else np.inf
        right = mag[i + 1] if i < len(theta2) - 1 else np.inf
        if mag[i] <= left and mag[i] <= right:
            if 0 < i < len(theta2) - 1:
                res = minimize_scalar(lambda t: abs(det_fn(t)), bounds=(theta2[i - 1], theta2[i + 1]),
                                      method="bounded", options={"xatol": 1e-12})
                t, v = float(res.x), float(res.fun)
            else:
                t, v = float(theta2[i]), float(mag[i])
            if v <= DET_ZERO_REL * scale:
                zeros.append(t)
    out = []
    for z in sorted(zeros):
        if not out or abs(z - out[-1]) > 1e-6:
            out.append(z)
    return out


def compute_controllability(params: Params, *, options: dict, inputs: dict) -> StageResult:
    """A, b, ctrb det and theta1/tau at the upright point; ctrb det along the inverted manifold (Fig. 6)."""
    import sympy as sp

    from acrobotctl.model.acrobot import grav, memo_coefficients, param_subs, theta1, theta1dot, theta2, theta2dot
    from acrobotctl.model.system import controllability_matrix
    from acrobotctl.stages.linearization import ctrb_det, numeric_fields, system_for

    system = system_for(params)
    origin = {theta1: 0, theta2: 0, theta1dot: 0, theta2dot: 0}
    u_up = -memo_coefficients(params)["e"] * sp.sin(0)  # trim at the upright point: 0
    A_exact, b_exact = system.jacobian_linearization(origin, u_up)
    A_exact, b_exact = sp.nsimplify(A_exact), sp.nsimplify(b_exact)
    W = controllability_matrix(A_exact, b_exact)
    det_exact = sp.nsimplify(W.det())

    c = sp.Matrix([[1, 0, 0, 0]])
    num_exact, den_exact = transfer_function(A_exact, b_exact, c)
    num = [float(v) for v in num_exact]
    den = [float(v) for v in den_exact]
    nz = np.trim_zeros(np.asarray(num), "f")
    gain = float(nz[0]) if nz.size else 0.0
    zeros = _roots(num)
    poles = _roots(den)
    s = sp.Symbol("s")
    tf_string = (f"({sp.factor(sp.Poly(num_exact, s).as_expr())}) / "
                 f"({sp.Poly(den_exact, s).as_expr()})").replace("**", "^")

    # theta2/tau as well: Section 3.2 says both obvious outputs have unstable zero dynamics.
    num2_exact, den2_exact = transfer_function(A_exact, b_exact, sp.Matrix([[0, 1, 0, 0]]))
    num2 = [float(v) for v in num2_exact]
    tf2 = {"num": num2, "den": [float(v) for v in den2_exact], "zeros": _roots(num2),
           "poles": _roots([float(v) for v in den2_exact]),
           "gain": float(np.trim_zeros(np.asarray(num2), "f")[0]),
           "string": (f"({sp.factor(sp.Poly(num2_exact, s).as_expr())}) / "
                      f"({sp.Poly(den2_exact, s).as_expr()})").replace("**", "^"),
           "input": "tau", "output": "theta2"}

    # Symbolic A, b, and the printed ones.
    A_sym, b_sym = symbolic_upright_linearization()
    A_memo, b_memo = printed_A_b()
    sym_A_ok = all(sp.simplify(v) == 0 for v in (A_sym - A_memo))
    sym_b_ok = all(sp.simplify(v) == 0 for v in (b_sym - b_memo))
    subs = param_subs(params)
    A_memo_num = np.array(A_memo.subs(subs), dtype=float)
    b_memo_num = np.array(b_memo.subs(subs), dtype=float).ravel()
    A_num = np.array(A_exact, dtype=float)
    b_num = np.array(b_exact, dtype=float).ravel()
    W_sym = controllability_matrix(A_sym, b_sym)
    det_sym = sp.factor(sp.simplify(W_sym.det()))
    A0 = A_sym.subs(grav, 0)
    cols_g0 = [sp.simplify(b_sym), sp.simplify(A0 * b_sym), sp.simplify(A0 * A0 * b_sym), sp.simplify(A0**3 * b_sym)]
    g0 = {
        "Ab": [str(v) for v in cols_g0[1]],
        "Ab_is_zero": all(v == 0 for v in cols_g0[1]),
        "A2b_is_zero": all(v == 0 for v in cols_g0[2]),
        "A3b_is_zero": all(v == 0 for v in cols_g0[3]),
        "rank": int(sp.Matrix.hstack(*cols_g0).rank()),
        "det": str(sp.simplify(det_sym.subs(grav, 0))),
    }

    # Along the inverted equilibrium manifold (the equilibrium artifact's samples), with the trim term.
    eq = inputs["equilibrium"]
    th2 = np.asarray(eq["inverted"]["theta2"], dtype=float)
    th1 = np.asarray(eq["inverted"]["theta1"], dtype=float)
    trim = np.asarray(eq["inverted"]["trim"], dtype=float)
    fields = numeric_fields(system)
    e = float(memo_coefficients(params)["e"])
    from acrobotctl.stages.equilibrium import beta_function

    beta = beta_function(params)

    def det_own(t2):
        t1 = -float(beta(t2))
        A, b = fields.linearization(np.array([t1, t2, 0.0, 0.0]), -e * math.sin(t1 + t2))
        return ctrb_det(A, b)

    def det_listing(t2):
        # linearize.m: theta1 -> -theta2/2 (the balanced manifold) and Jac[f] without the u0 dg/dx term.
        A, b = fields.linearization(np.array([-t2 / 2, t2, 0.0, 0.0]), 0.0)
        return ctrb_det(A, b)

    det_manifold = np.array([ctrb_det(*fields.linearization(np.array([a1, a2, 0.0, 0.0]), u))
                             for a1, a2, u in zip(th1, th2, trim)])
    det_list = np.array([det_listing(t) for t in th2])
    zeros_own = find_det_zeros(th2, det_manifold, det_own)
    zeros_list = find_det_zeros(th2, det_list, det_listing)
    if not np.all(np.isfinite(det_manifold)):
        raise StageError("controllability: the controllability determinant is not finite on the inverted manifold")
    det_upright_float = float(det_exact)

    data = {
        "point": {"theta1": 0.0, "theta2": 0.0, "theta1dot": 0.0, "theta2dot": 0.0, "u0": 0.0},
        "A": A_num,
        "b": b_num,
        "A_exact": [[str(v) for v in row] for row in A_exact.tolist()],
        "b_exact": [str(v) for v in b_exact],
        "A_symbolic": [[str(v) for v in row] for row in A_sym.tolist()],
        "b_symbolic": [str(v) for v in b_sym],
        "ctrb_det": det_upright_float,
        "ctrb_det_exact": str(det_exact),
        "ctrb_det_symbolic": str(det_sym),
        "transfer_function": {"num": num, "den": den, "zeros": zeros, "poles": poles, "gain": gain,
                              "num_exact": [str(v) for v in num_exact], "den_exact": [str(v) for v in den_exact],
                              "string": tf_string, "input": "tau", "output": "theta1"},
        "transfer_function_theta2": tf2,
        "open_loop_unstable": any(p["re"] > 1e-9 for p in poles),
        "gravity_free": g0,
        "manifold": {"theta2": th2, "theta1": th1, "det": det_manifold,
                     "method": "A = df/dx + u_e dg/dx at (theta1, theta2) = (-beta(theta2), theta2), this set's inverted manifold"},
        "det_zeros_theta2": zeros_own,
        "manifold_listing": {"theta2": th2, "det": det_list, "det_zeros_theta2": zeros_list,
                             "method": "linearize.m: theta1 -> -theta2/2 (balanced manifold) for every set, Jac[f] without u0 dg/dx"},
    }
    # What the printed eq. (3) (G2 = +e sin(th1 + th2)) would give for the lower block of A at the upright point.
    co = {k: float(v) for k, v in memo_coefficients(params).items()}
    M0 = np.array([[co["a"] + co["b"] + 2 * co["c"], co["b"] + co["c"]], [co["b"] + co["c"], co["b"]]])
    dG_printed = np.array([[-co["d"] - co["e"], -co["e"]], [co["e"], co["e"]]])
    A_printed_eq3 = np.array(A_num)
    A_printed_eq3[2:, :2] = -np.linalg.solve(M0, dG_printed)
    data["A_with_printed_eq3"] = A_printed_eq3
    claims = _claims(params, data, sym_A_ok=sym_A_ok, sym_b_ok=sym_b_ok, A_memo_num=A_memo_num, b_memo_num=b_memo_num)
    return StageResult(data=data, claims=claims)


compute = compute_controllability


def _claims(params: Params, data: dict, *, sym_A_ok, sym_b_ok, A_memo_num, b_memo_num) -> list[Claim]:
    import sympy as sp

    A, b = np.asarray(data["A"]), np.asarray(data["b"])
    errA = float(np.max(np.abs(A - A_memo_num)))
    errb = float(np.max(np.abs(b - b_memo_num)))
    tf = data["transfer_function"]
    g0 = data["gravity_free"]
    zeros = data["det_zeros_theta2"]
    at_pi = len(zeros) == 2 and all(abs(abs(z) - math.pi) < 1e-6 for z in zeros)
    rhp = [z for z in tf["zeros"] if z["re"] > 1e-9 and abs(z["im"]) < 1e-9]
    claims = [
        Claim(
            id="controllability.A_upright",
            memo=[["0", "0", "1", "0"], ["0", "0", "0", "1"], ["g/l1", "-g m2/(l1 m1)", "0", "0"],
                  ["-g/l1", "g (l1 m1 + l1 m2 + l2 m2)/(l1 l2 m1)", "0", "0"]],
            computed={"symbolic": data["A_symbolic"], "numeric": data["A"], "max_abs_diff_numeric": errA,
                      "A_with_printed_eq3": data["A_with_printed_eq3"]},
            agrees=bool(sym_A_ok and errA < 1e-12),
            note=("Reproduced exactly, symbolically in l1, l2, m1, m2, g and numerically for this set, with G derived "
                  "from V = d cos th1 + e cos(th1 + th2) (G2 = -e sin(th1 + th2)). The printed eq. (3) (G2 = +e sin) "
                  "would give a different lower block, -M(0)^{-1} dG/dtheta = "
                  + str(np.round(data["A_with_printed_eq3"][2:, :2], 6).tolist())
                  + ", which the printed A contradicts: eq. (3) is the typo, A is right."),
            where="Section 3.1, A at theta = 0",
            tolerance={"symbolic": SYMBOLIC_NOTE, "numeric": 1e-12},
        ),
        Claim(
            id="controllability.b_upright",
            memo=["0", "0", "-(l1 + l2)/(l1^2 l2 m1)", "(l1^2 m1 + (l1 + l2)^2 m2)/(l1^2 l2^2 m1 m2)"],
            computed={"symbolic": data["b_symbolic"], "numeric": data["b"], "max_abs_diff_numeric": errb},
            agrees=bool(sym_b_ok and errb < 1e-12),
            note="b = g(0) = (0, M(0)^{-1} (0, 1)); reproduced exactly.",
            where="Section 3.1, b at theta = 0",
            tolerance={"symbolic": SYMBOLIC_NOTE, "numeric": 1e-12},
        ),
        Claim(
            id="controllability.controllable_upright",
            memo="the linearization is completely controllable at theta1 = theta2 = 0 (straight up)",
            computed={"ctrb_det": data["ctrb_det"], "ctrb_det_exact": data["ctrb_det_exact"],
                      "ctrb_det_symbolic": data["ctrb_det_symbolic"]},
            agrees=bool(abs(data["ctrb_det"]) > 0),
            note="det [b, Ab, A^2 b, A^3 b] at the upright point, exact rational.",
            where="Section 3.1, eq. (5)",
        ),
        Claim(
            id="controllability.gravity_needed",
            memo="equation (5) is not satisfied if g = 0 (Ab is zero)",
            computed=g0,
            agrees=False if not g0["Ab_is_zero"] else True,
            note=("With g = 0 the controllability determinant is indeed 0 (rank 2), but Ab is not zero: A = [[0, I], "
                  "[K, 0]] with K proportional to g, so Ab = (b3, b4, 0, 0) (the lower half of b moved up) and it is "
                  "A^2 b = (0, 0, K (b3, b4)) and A^3 b that vanish. The conclusion (gravity is needed) stands; the "
                  "parenthesis should read 'A^2 b is zero'."),
            where="Section 3.1, after Fig. 5",
        ),
        Claim(
            id="controllability.rhp_zero",
            memo="inertial coupling shows as a right half plane zero of theta1/tau",
            computed={"zeros": tf["zeros"]},
            agrees=bool(rhp),
            note="A real zero in the right half plane: theta1/tau is non-minimum phase.",
            where="Section 3.1, before the transfer function",
            tolerance=1e-9,
        ),
        Claim(
            id="controllability.open_loop_unstable",
            memo="solving for the poles of this transfer function verifies that the acrobot is open loop unstable",
            computed={"poles": tf["poles"]},
            agrees=bool(data["open_loop_unstable"]),
            note="At least one pole with positive real part (the poles come in pairs +-p: det(sI - A) is even in s).",
            where="Section 3.1, after the transfer function",
            tolerance=1e-9,
        ),
    ]
    rhp2 = [z for z in data["transfer_function_theta2"]["zeros"] if z["re"] > 1e-9 and abs(z["im"]) < 1e-9]
    claims.append(Claim(
        id="controllability.obvious_outputs_unstable_zero_dynamics",
        memo="both of the obvious output functions (theta1 and theta2) have unstable zero dynamics",
        computed={"theta1/tau zeros": tf["zeros"], "theta2/tau zeros": data["transfer_function_theta2"]["zeros"]},
        agrees=bool(rhp and rhp2),
        note=("Checked on the linearization at the upright point: the zero dynamics of (A, b, c) have the "
              "transfer-function zeros as eigenvalues (A, b controllable), and both theta1/tau and theta2/tau have a "
              "real zero in the right half plane. The nonlinear statement is not tested beyond this."),
        where="Section 3.2, input/output linearization paragraph",
        tolerance=1e-9,
    ))
    if params.physical() == TABLE1_BALANCED:
        s, tf_memo = printed_transfer_function()
        num_m, den_m = sp.fraction(sp.cancel(tf_memo))
        lead = sp.Poly(den_m, s).LC()
        memo_num = [float(v / lead) for v in sp.Poly(num_m, s).all_coeffs()]
        memo_den = [float(v / lead) for v in sp.Poly(den_m, s).all_coeffs()]
        same_den = np.allclose(memo_den, tf["den"], rtol=0, atol=1e-12)
        same_num = np.allclose(memo_num, tf["num"][-len(memo_num):], rtol=0, atol=1e-12)
        flipped = np.allclose(memo_num, [-v for v in tf["num"][-len(memo_num):]], rtol=0, atol=1e-12)
        claims.append(Claim(
            id="controllability.transfer_function",
            memo={"string": "3 (s + 2 sqrt(5/3)) (s - 2 sqrt(5/3)) / (4 (s^4 - 60 s^2 + 400))",
                  "num": memo_num, "den": memo_den},
            computed={"num": tf["num"], "den": tf["den"], "string": tf["string"], "gain": tf["gain"]},
            agrees=bool(same_den and same_num),
            note=("The poles and zeros agree (zeros +-2 sqrt(5/3) = +-2.582, den s^4 - 60 s^2 + 400) but the printed "
                  "sign is wrong" if (same_den and flipped) else "Compare num and den.")
                 + (": theta1/tau = -3 (s^2 - 20/3) / (4 (s^4 - 60 s^2 + 400)). Its high-frequency gain is "
                    "b3 = (M^{-1})_12 = -(b + c)/det M(0) = -3/4 < 0: a positive hip torque first accelerates link 1 "
                    "the other way, the very inertial coupling the memo describes in the sentence before. The printed A "
                    "and b (which the memo and this stage agree on) give the minus sign; DC gain "
                    "-3 (-20/3)/(4 * 400) = +1/80." if (same_den and flipped) else ""),
            where="Section 3.1, transfer function (balanced values)",
            tolerance=1e-12,
            affects="sign of the theta1 response; report's transfer-function table",
        ))
    own = np.asarray(data["manifold"]["det"], dtype=float)
    lst = np.asarray(data["manifold_listing"]["det"], dtype=float)
    rel_diff = float(np.max(np.abs(lst - own)) / max(float(np.max(np.abs(own))), 1e-300))
    claims.append(Claim(
        id="controllability.fig6_method",
        memo="linearize.m: det of the controllability matrix of Jac[f[x], x] and g[x] at x1 -> -x2/2, x3 = x4 = 0, for both sets",
        computed={"max |det_listing - det| / max |det|": rel_diff,
                  "det_at_theta2_pi_over_2": {"listing": float(np.interp(math.pi / 2, data["manifold"]["theta2"], lst)),
                                              "this stage": float(np.interp(math.pi / 2, data["manifold"]["theta2"], own))}},
        agrees=bool(rel_diff < 1e-9),
        note=("Section 3.1 defines A = d(f + g u)/dx at (x0, u0), which includes u0 dg/dx; linearize.m drops that term "
              "(Jac[f[x], x] only), and it substitutes the balanced manifold theta1 = -theta2/2 for both parameter "
              "sets, which for d != e are not equilibria. Fig. 6 therefore shows a different curve from the "
              "determinant along each set's own equilibrium manifold; manifold_listing reproduces the listing, "
              "manifold is the defined quantity. The curves agree at theta2 = 0 (u0 = 0 there)."),
        where="Fig. 6; linearize.m",
        tolerance=1e-9,
        affects="Fig. 6",
    ))
    claims.append(Claim(
        id="controllability.det_zeros_theta2",
        memo="the system is controllable except at points where theta2 = +-pi (Fig. 6, both parameter sets)",
        computed={"det_zeros_theta2": zeros, "det_at_theta2_pm_pi": [float(data["manifold"]["det"][0]),
                                                                    float(data["manifold"]["det"][-1])],
                  "listing_det_zeros_theta2": data["manifold_listing"]["det_zeros_theta2"]},
        agrees=bool(at_pi),
        note=("On this set's own inverted manifold (theta1 = -beta(theta2), trim term kept) the determinant vanishes "
              "exactly at theta2 = +-pi, where the centre of mass sits on the bar (d = e)." if at_pi else
              "On this set's own inverted manifold (theta1 = -beta(theta2), trim term kept) the determinant does not "
              f"vanish anywhere on [-pi, pi] (zeros found: {zeros}); at theta2 = +-pi the centre of mass is still above "
              "the bar (d != e) and gravity still couples the links. The memo's zeros at +-pi come from linearize.m, "
              "which evaluates every set on the balanced manifold theta1 = -theta2/2 (and drops u0 dg/dx): that variant "
              "(manifold_listing) does vanish at +-pi, but for this set those points are not equilibria.")
             + " Zero test: sign change (Brent) or |det| < 1e-9 max |det| at a refined local minimum.",
        where="Section 3.1, Fig. 6; linearize.m",
        tolerance=DET_ZERO_REL,
        affects="Fig. 6 (right)",
    ))
    return claims


def summarize(artifact: dict) -> str:
    """Readable summary for stdout."""
    from acrobotctl.stages.equilibrium import _claims_summary

    tf = artifact["transfer_function"]
    fmt_row = lambda row: "[" + ", ".join(f"{v:10.6g}" for v in row) + "]"
    lines = [f"controllability ({artifact['meta']['params_name']}): linearization at theta = 0, thetadot = 0, u0 = 0",
             "  A ="]
    lines += ["    " + fmt_row(r) for r in artifact["A"]]
    lines.append("  b = " + fmt_row(artifact["b"]))
    lines.append(f"  det [b, Ab, A^2b, A^3b] = {artifact['ctrb_det']:.10g}  ({artifact['ctrb_det_exact']})")
    lines.append(f"  theta1/tau = {tf['string']}")
    zs = ", ".join(f"{z['re']:.6g}{z['im']:+.3g}j" if abs(z["im"]) > 1e-12 else f"{z['re']:.6g}" for z in tf["zeros"])
    ps = ", ".join(f"{p['re']:.6g}{p['im']:+.3g}j" if abs(p["im"]) > 1e-12 else f"{p['re']:.6g}" for p in tf["poles"])
    lines.append(f"    zeros: {zs}; poles: {ps}; gain {tf['gain']:.6g}")
    dets = np.asarray(artifact["manifold"]["det"], dtype=float)
    lines.append(f"  inverted manifold: det in [{dets.min():.6g}, {dets.max():.6g}], zeros at theta2 = "
                 + (", ".join(f"{z:.6f}" for z in artifact["det_zeros_theta2"]) or "none"))
    lines.append(_claims_summary(artifact["claims"]))
    return "\n".join(lines)
