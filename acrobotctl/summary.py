"""Plain-text pieces shared by the stages' stdout summaries (no computation, no I/O).

One style for claims in every stage: ``✓ id`` when the computation agrees with the memo (or a check
holds), ``✗ id: reason`` when not; lines of at most :data:`WIDTH` characters, values written as numbers
and words (no Python reprs, no ``null``).
"""

from __future__ import annotations

import math
from typing import Any

WIDTH = 100


def plain(value: Any, digits: int = 6) -> str:
    """A value for people: numbers with ``digits`` significant digits, lists in brackets, mappings as
    ``key = value`` pairs, None as ``none``.

    Parameters
    ----------
    value : Any
        A value from an artifact (JSON types) or a claim.
    digits : int
        Significant digits of floats.

    Returns
    -------
    str
        Booleans as ``yes`` / ``no``; non-finite floats as ``nan``, ``inf``, ``-inf``; other
        objects by ``str``.
    """
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.{digits}g}" if math.isfinite(value) else str(value)
    if isinstance(value, str):
        return value
    if isinstance(value, dict):
        return ", ".join(f"{k} = {plain(v, digits)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(plain(v, digits) for v in value) + "]"
    return str(value)


def _clip(line: str, width: int = WIDTH) -> str:
    return line if len(line) <= width else line[: width - 1] + "…"


def claim_line(claim, indent: str = "    ") -> str:
    """``✓ id`` or ``✗ id: reason`` (the first sentence of the claim's note, else what was computed).

    Parameters
    ----------
    claim : Claim
        The claim.
    indent : str
        Prepended to the line.

    Returns
    -------
    str
        One line of at most :data:`WIDTH` characters (cut with ``…``).
    """
    if claim.agrees:
        return _clip(f"{indent}✓ {claim.id}")
    reason = (claim.note or "").strip().split(". ")[0].rstrip(".") or f"computed {plain(claim.computed)}"
    return _clip(f"{indent}✗ {claim.id}: {reason}")


def claims_summary(claims) -> str:
    """A count line, then one line per claim (``✓ id`` / ``✗ id: reason``), memo claims first.

    Parameters
    ----------
    claims : sequence of Claim
        The artifact's ``claims``.

    Returns
    -------
    str
        ``"  claims: N agree, M disagree"`` and the claim lines, each at most :data:`WIDTH` characters.
    """
    claims = list(claims)
    bad = sum(not c.agrees for c in claims)
    lines = [f"  claims: {len(claims) - bad} agree, {bad} disagree"]
    for kind in ("memo", "check"):
        lines += [claim_line(c) for c in claims if c.kind == kind]
    return "\n".join(lines)
