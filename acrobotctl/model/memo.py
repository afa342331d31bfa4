"""Numbers printed in the memo and its listings, defined once.

Table 1 gives two parameter sets, "Balanced Value" and "Actual Value" (the UCB acrobot); the
listings substitute them as acrobot.m's ``balance[]`` and ``real[]`` (the latter with the
gravity 98/100 where Table 1 has 9.8), and approximate.m / schedule.m evaluate beta by an odd
quintic fit made for the UCB acrobot. Code that behaves differently for "the memo's balanced
set" or "the memo's UCB set" asks :func:`table1_column` about the physical values, never about
the name a parameter set was given.
"""

from __future__ import annotations

# Table 1: l1, l2 [m], m1, m2 [kg], g [m/s^2].
TABLE1_BALANCED = {"l1": 0.5, "l2": 1.0, "m1": 8.0, "m2": 8.0, "g": 10.0}
TABLE1_ACTUAL = {"l1": 0.5, "l2": 0.75, "m1": 7.0, "m2": 8.0, "g": 9.8}
TABLE1_COLUMNS = {"Balanced Value": TABLE1_BALANCED, "Actual Value": TABLE1_ACTUAL}

# acrobot.m: balance[] and real[] (the listing's parameter substitutions), and the Table 1 column of each.
LISTING_SUBSTITUTIONS = {
    "balance[]": {"l1": 0.5, "l2": 1.0, "m1": 8.0, "m2": 8.0, "g": 10.0},
    "real[]": {"l1": 0.5, "l2": 0.75, "m1": 7.0, "m2": 8.0, "g": 98 / 100},
}
LISTING_OF_COLUMN = {"Balanced Value": "balance[]", "Actual Value": "real[]"}

# approximate.m / schedule.m: Params alpha1, alpha3, alpha5 of beta(x) ~ alpha1 x + alpha3 x^3 + alpha5 x^5
# (the UCB acrobot, Table 1's actual values).
LISTING_BETA_FIT = (0.4397, 0.00108799, -0.0018839)


def table1_column(params) -> str | None:
    """The Table 1 column ("Balanced Value" or "Actual Value") whose values ``params`` has exactly, else None.

    Parameters
    ----------
    params : Params
        The parameter set; only its physical values (l1, l2, m1, m2, g) are compared.

    Returns
    -------
    str or None
        The column name, or None when the values match neither column exactly.
    """
    physical = params.physical()
    for column, values in TABLE1_COLUMNS.items():
        if physical == values:
            return column
    return None


def is_table1_balanced(params) -> bool:
    """True when ``params`` is Table 1's balanced column (the set the memo's balanced-only results are for).

    Parameters
    ----------
    params : Params
        The parameter set (physical values compared exactly).

    Returns
    -------
    bool
    """
    return table1_column(params) == "Balanced Value"


def is_table1_actual(params) -> bool:
    """True when ``params`` is Table 1's actual (UCB) column (the set the listings' beta fit is for).

    Parameters
    ----------
    params : Params
        The parameter set (physical values compared exactly).

    Returns
    -------
    bool
    """
    return table1_column(params) == "Actual Value"
