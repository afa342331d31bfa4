"""HTML (jinja2, autoescaped, from templates/) and PDF (WeasyPrint, from the same HTML).

The HTML is self-contained apart from the figures, which it references by relative
path (``figures/*.svg``), so the report folder can be mailed or published as is;
the stylesheet is inlined. The HTML contains no dates and no timings, so the same
artifacts give the same bytes.

PDF: WeasyPrint renders the written report.html (figures resolved relative to it).
For byte stability the document gets fixed metadata (title, no creation or
modification date: the template carries ``dcterms.created`` / ``dcterms.modified``
from ``SOURCE_DATE_EPOCH`` only when it is set) and a fixed PDF identifier
derived from the HTML's content instead of a random one.
"""

from __future__ import annotations

import hashlib
import os
import re
from datetime import datetime, timezone
from pathlib import Path
from typing import Any


def template_dirs() -> list[Path]:
    """Installed package data (acrobotctl/templates), then a checkout's templates/."""
    package = Path(__file__).resolve().parent.parent
    # A regular install puts the templates in acrobotctl/templates (a namespace package, whose
    # importlib.resources path is not a plain folder); an editable one maps that name to the checkout.
    dirs = [package / "templates"]
    try:
        from importlib.resources import files

        dirs.append(Path(str(files("acrobotctl.templates"))))
    except (ModuleNotFoundError, TypeError, ValueError):
        pass
    dirs.append(package.parent / "templates")
    return [d for d in dirs if (d / "report.html.j2").is_file()]


def source_date() -> str | None:
    """SOURCE_DATE_EPOCH as an ISO date (reproducible-builds.org convention), or None when unset."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if not epoch:
        return None
    try:
        return datetime.fromtimestamp(int(epoch), tz=timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    except (ValueError, OverflowError, OSError):
        return None


def _finalize(value):
    """Every ``{{ ... }}`` of the template: user text with its invisible layout characters (U+202E and the
    like) shown as [U+XXXX] and at most MAX_TEXT characters; markup of our own (the stylesheet) untouched."""
    import markupsafe

    from acrobotctl.report.formatting import clip, neutralize

    if isinstance(value, str) and not isinstance(value, markupsafe.Markup):
        return _LONG_RUN.sub(_breakable, clip(neutralize(value)))
    return value


# A run of 60 or more characters without a space (no word of the report's own is that long) gets a zero-width
# space every 30 characters: a place to wrap. CSS overflow-wrap alone would do, but WeasyPrint takes minutes to
# lay out a 10^4-character word that way.
_LONG_RUN = re.compile(r"\S{60,}")


def _breakable(m) -> str:
    w = m.group()
    return "\u200b".join(w[i : i + 30] for i in range(0, len(w), 30))


def environment(template_dir: Path | None = None):
    """The jinja2 environment of the report templates: autoescaped, strict, user text neutralized and clipped.

    Parameters
    ----------
    template_dir : Path, optional
        The folder holding ``report.html.j2`` and ``report.css``; None means :func:`template_dirs`.

    Returns
    -------
    jinja2.Environment
        The environment, with the ``math`` test and the ``reader`` filter.

    Raises
    ------
    CacheError
        If no template folder is found.
    """
    import jinja2

    dirs = [template_dir] if template_dir is not None else template_dirs()
    if not dirs:
        from acrobotctl.errors import CacheError

        raise CacheError("report templates not found (templates/report.html.j2); reinstall the package")
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader([str(d) for d in dirs]),
        autoescape=True,  # every string (parameter names, descriptions, claims) is escaped
        finalize=_finalize,  # ... with bidi and control characters made visible, and cut when very long
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    import markupsafe

    from acrobotctl.report.errata import reader_text

    env.tests["math"] = lambda v: isinstance(v, markupsafe.Markup)  # a typeset formula (inline SVG)
    # The document's text: ASCII mathematics of the stages (theta1, x**2, +-) as people write it; the tables'
    # CSV and Markdown files keep the stages' text as is.
    env.filters["reader"] = lambda v: reader_text(v) if isinstance(v, str) else v
    return env


def context(result) -> dict[str, Any]:
    """The variables the report template is rendered with.

    Parameters
    ----------
    result : ReportResult
        The built report: parameters, stage outcomes and sections.

    Returns
    -------
    dict
        Template variable name -> value (sections, figures, tables, the errata summary, the version, the
        source date and so on).
    """
    from acrobotctl import __version__
    from acrobotctl.report.document import FigureItem, TableItem

    figures = [it for s in result.sections for it in s.items if isinstance(it, FigureItem)]
    tables = [it for s in result.sections for it in s.items if isinstance(it, TableItem)]
    return {
        "errata_brief": errata_brief(tables),
        "errata_formulas": errata_formulas(tables),
        "n_reproduced": sum(len(t.table.rows) for t in tables if t.table is not None and t.id == "reproduced"),
        "params": result.params,
        "sections": result.sections,
        "outcomes": result.outcomes,
        "figures": figures,
        "tables": tables,
        "version": __version__,
        "source_date": source_date(),
        "is_figure": lambda it: isinstance(it, FigureItem),
    }


def errata_formulas(tables) -> dict[str, list]:
    """The typeset derivation of each erratum of the errata table that has one (errata.DERIVATION_TEX).

    Parameters
    ----------
    tables : list of TableItem
        The report's table items; only the one with id ``errata`` is read.

    Returns
    -------
    dict
        Claim id -> the formulas as inline SVG markup, in order.
    """
    import markupsafe

    from acrobotctl.report import math as M
    from acrobotctl.report.errata import DERIVATION_TEX

    out: dict[str, list] = {}
    for t in tables:
        if t.table is None or t.id != "errata":
            continue
        for row in t.table.rows:
            if row[0] in DERIVATION_TEX:
                out[row[0]] = [markupsafe.Markup(M.svg(tex, 10.0)) for tex in DERIVATION_TEX[row[0]]]
    return out


def errata_brief(tables) -> list[tuple[str, list[tuple[str, str, str, str]]]]:
    """The report's opening summary of the errata: (consequence, [(summary, claim id, sets, anchor of its card)])
    per consequence, most consequential first, from the errata table (already ranked).

    Parameters
    ----------
    tables : list of TableItem
        The report's table items; only the one with id ``errata`` (when it has a table) is read.

    Returns
    -------
    list of (str, list of (str, str, str, str))
        ``(consequence, [(summary, claim id, sets, card anchor)])`` in the table's order; empty without errata.
    """
    groups: dict[str, list] = {}
    for t in tables:
        if t.table is None or t.id != "errata":
            continue
        for i, row in enumerate(t.table.rows):
            claim, sets, _, consequence, brief = row[:5]
            groups.setdefault(consequence, []).append((brief, claim, sets, f"errata-{i + 1}"))
    return list(groups.items())


def render_html(result, template_dir: Path | None = None) -> str:
    """The report's HTML, with the stylesheet inlined.

    Parameters
    ----------
    result : ReportResult
        The built report.
    template_dir : Path, optional
        The template folder; None means :func:`template_dirs`.

    Returns
    -------
    str
        The HTML document (the same artifacts give the same text).

    Raises
    ------
    CacheError
        If no template folder is found.
    """
    env = environment(template_dir)
    css = env.loader.get_source(env, "report.css")[0]
    return unique_formula_ids(env.get_template("report.html.j2").render(css=css, **context(result)))


_FORMULA = re.compile(r'<svg class="math".*?</svg>', re.S)
_FORMULA_PREFIX = re.compile(r'\bid="(m[0-9a-f]{10})-')


def unique_formula_ids(html: str) -> str:
    """The HTML with the ids of a formula that appears more than once (the same polynomial for two controllers)
    made unique: its second and later copies get ``-2``, ``-3``, ... after the formula's prefix (in page order,
    so the same document gives the same text).

    Parameters
    ----------
    html : str
        The rendered document.

    Returns
    -------
    str
        The document, every id in it unique.
    """
    seen: dict[str, int] = {}

    def renumber(m: re.Match) -> str:
        block = m.group(0)
        found = _FORMULA_PREFIX.search(block)
        if found is None:
            return block
        prefix = found.group(1)
        seen[prefix] = seen.get(prefix, 0) + 1
        if seen[prefix] == 1:
            return block
        return block.replace(f"{prefix}-", f"{prefix}-{seen[prefix]}-")

    return _FORMULA.sub(renumber, html)


def write_pdf(html_path: Path, pdf_path: Path) -> None:
    """Render report.html to PDF with WeasyPrint (needs Pango; see docs/report.md).

    Parameters
    ----------
    html_path : Path
        The written HTML report; its figures are resolved relative to its folder.
    pdf_path : Path
        The PDF file to write.

    Raises
    ------
    StageError
        If WeasyPrint cannot load its system libraries.
    """
    try:
        import weasyprint
    except OSError as exc:  # Pango/GObject missing: WeasyPrint fails when it loads the libraries
        from acrobotctl.errors import StageError

        raise StageError(
            f"PDF: WeasyPrint cannot load its system libraries ({exc}); install Pango "
            "(see docs/report.md) or use --format html"
        ) from None
    html_bytes = Path(html_path).read_bytes()
    identifier = hashlib.md5(html_bytes).hexdigest().encode()  # stable, content-derived PDF /ID
    doc = weasyprint.HTML(filename=str(html_path), base_url=str(Path(html_path).parent))
    doc.write_pdf(str(pdf_path), pdf_identifier=identifier, uncompressed_pdf=False)
