"""Plain-text pieces shared by the stages' stdout summaries (no computation, no I/O)."""

from __future__ import annotations


def claims_summary(claims) -> str:
    """One line counting the claims that agree and disagree, then one line per disagreeing claim id.

    Parameters
    ----------
    claims : sequence of Claim
        The artifact's ``claims``.

    Returns
    -------
    str
        ``"  claims: N agree, M disagree"`` followed by ``"\\n    differs: <id>"`` for each disagreement.
    """
    bad = [c.id for c in claims if not c.agrees]
    head = f"  claims: {len(claims) - len(bad)} agree, {len(bad)} disagree"
    return head + ("".join(f"\n    differs: {i}" for i in bad) if bad else "")
