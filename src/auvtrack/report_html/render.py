"""The page, its tables and its figures, rendered from the jinja2 templates of ``templates/``.

jinja2 autoescapes every value the templates insert; the fragments of :mod:`.cells` (and those rendered here) are
:class:`markupsafe.Markup` and go in as they are. The style sheet is ``templates/report.css``, inlined in the page.

Figures. Each is embedded as a ``data:`` URI and wrapped in a link to itself (``href="#fig-<stem>"``): the style
sheet's ``figure:target`` rule then shows that same image at its full pixel size over the page, with a link that
closes it (no script, and the image is not embedded twice). A PNG written by :func:`auvtrack.figures.save_figure`
carries the pixel height of its smallest text (the ``auvtrack:min-text-px`` text chunk); the page never shows such
a figure narrower than the width at which that text is :data:`LEGIBLE_PX` CSS pixels high (``min-width``; a figure
box that is then wider than a phone scrolls sideways inside itself, as the tables do). Printed, figures fit the page.
"""

from __future__ import annotations

import base64
import math
import struct
import zlib
from collections.abc import Iterable, Mapping, Sequence
from datetime import UTC, datetime
from functools import cache
from pathlib import Path
from typing import Any

import jinja2
from markupsafe import Markup

from auvtrack._version import __version__
from auvtrack.figures import MIN_TEXT_KEY
from auvtrack.io import atomic_write_text

__all__ = [
    "CSP",
    "CSS",
    "LEGIBLE_PX",
    "MIN_TEXT_KEY",
    "figure_html",
    "figures_section",
    "page",
    "png_info",
    "render",
    "table",
    "write_report",
]

TEMPLATES = Path(__file__).with_name("templates")

CSS = (TEMPLATES / "report.css").read_text(encoding="utf-8")

# no script, font, style sheet or image from anywhere but this file (data: images and the inline style sheet)
CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"

LEGIBLE_PX = 9.0  # the smallest text height a figure may be shown at [CSS px]

_MIME = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg", ".jpeg": "image/jpeg"}

WIDE_PX = 480  # a figure that needs more than this to be legible takes a whole row of the grid [CSS px]


@cache
def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        autoescape=True,  # every template is HTML: nothing goes in unescaped unless it is Markup
        undefined=jinja2.StrictUndefined,  # a misspelt variable is an error, not an empty cell
        trim_blocks=True,
        lstrip_blocks=True,
    )


def render(template: str, **context: Any) -> Markup:
    """Render ``templates/<template>`` with ``context``.

    Parameters
    ----------
    template : str
        File name under ``templates/``.
    **context
        Its variables (plain strings are escaped, :class:`markupsafe.Markup` is not).

    Returns
    -------
    markupsafe.Markup
        The HTML.
    """
    return Markup(_environment().get_template(template).render(**context))


def table(
    head: Sequence[str],
    rows: Iterable[Sequence[Markup | str]],
    *,
    numeric: Iterable[int] = (),
    caption: str = "",
    row_classes: Sequence[str] | None = None,
    table_id: str = "",
    wrap: Iterable[int] = (),
) -> Markup:
    """A table in a box that scrolls sideways on screen (and wraps to the page's width when printed).

    Parameters
    ----------
    head : sequence of str
        Column headings (text).
    rows : iterable of sequence
        Cells: :class:`markupsafe.Markup` fragments or text.
    numeric : iterable of int
        Columns aligned right, in tabular figures.
    caption : str
        Text above the box (it wraps at the page's width, not at the table's).
    row_classes : sequence of str, optional
        CSS class of each row (``"group"`` starts a group).
    table_id : str
        ``id`` of the table.
    wrap : iterable of int
        Columns of prose that wrap on screen too.

    Returns
    -------
    markupsafe.Markup
        The HTML.
    """
    numeric, wrap = set(numeric), set(wrap)
    classes = ["num" if i in numeric else "wrap" if i in wrap else "" for i in range(len(head))]
    rows = [list(r) for r in rows]
    if any(len(r) != len(head) for r in rows):
        raise ValueError(f"every row must have {len(head)} cells")
    row_classes = list(row_classes) if row_classes else [""] * len(rows)
    return render(
        "table.html.j2", head=list(zip(head, classes, strict=True)), rows=list(zip(rows, row_classes, strict=True)),
        classes=classes, caption=caption, table_id=table_id,
    )  # fmt: skip


# ------------------------------------------------------------------ figures
def png_info(data: bytes) -> tuple[int, int, dict[str, str]] | None:
    """Width, height and text chunks of a PNG (from its chunks before the image data); None if not a PNG.

    Parameters
    ----------
    data : bytes
        The file.

    Returns
    -------
    (int, int, dict) or None
        Pixel width, pixel height, ``tEXt`` / ``zTXt`` keyword -> text.
    """
    if data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        return None
    width, height = struct.unpack(">II", data[16:24])
    texts: dict[str, str] = {}
    pos = 8
    while pos + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[pos : pos + 8])
        body = data[pos + 8 : pos + 8 + length]
        if kind in (b"IDAT", b"IEND"):
            break  # matplotlib writes its text chunks before the pixels
        if kind == b"tEXt" and b"\0" in body:
            key, value = body.split(b"\0", 1)
            texts[key.decode("latin-1")] = value.decode("latin-1")
        elif kind == b"zTXt" and b"\0" in body:
            key, rest = body.split(b"\0", 1)
            texts[key.decode("latin-1")] = zlib.decompress(rest[1:]).decode("latin-1")
        pos += 12 + length
    return width, height, texts


def figure_html(path: str | Path, caption: str = "") -> Markup:
    """A ``<figure>`` embedding the image file ``path`` as a ``data:`` URI (PNG, SVG or JPEG), a link to itself.

    Parameters
    ----------
    path : str or Path
        The image file.
    caption : str
        What the figure shows (default: its file name, which says little: callers pass a caption).

    Returns
    -------
    markupsafe.Markup
        The figure's HTML: an ``img`` with ``alt``, ``data-file`` and, for PNG, ``width`` and ``height`` (and, when
        the PNG records its smallest text, ``data-min-text-px`` and the ``--legible`` width), in an enlarge link.
    """
    path = Path(path)
    mime = _MIME.get(path.suffix.lower())
    if mime is None:
        raise ValueError(f"cannot embed {path.name}: not one of {', '.join(_MIME)}")
    data = path.read_bytes()
    info = png_info(data) if mime == "image/png" else None
    width = height = min_text = legible = None
    if info:
        width, height, texts = info
        try:
            min_text = float(texts[MIN_TEXT_KEY])
        except (KeyError, ValueError):
            min_text = None
        if min_text and math.isfinite(min_text) and min_text > 0:
            # the CSS width at which the smallest text is LEGIBLE_PX high (never more than the image's own width)
            legible = min(width, math.ceil(LEGIBLE_PX / min_text * width))
        else:
            min_text = None
    return render(
        "figure.html.j2", fid="fig-" + path.stem, uri=f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}",
        caption=caption or path.name, file=path.name, width=width, height=height, min_text=min_text,
        legible=legible, wide=bool(legible and legible > WIDE_PX),
    )  # fmt: skip


def figures_section(figures: Sequence[str | Path], captions: Mapping[str, str] | None = None, note: str = "") -> Markup:
    """Every figure of ``figures`` in a grid, captioned from ``captions`` (file stem -> text); ``note`` if none.

    Parameters
    ----------
    figures : sequence of str or Path
        PNG files, in the order shown.
    captions : mapping, optional
        File stem -> caption (default: the file name).
    note : str
        Shown instead of the grid when there are no figures.
    """
    captions = captions or {}
    items = [figure_html(p, captions.get(Path(p).stem, "")) for p in figures]
    return render("figures.html.j2", figures=items, note=note or "No figures were drawn.")


# ------------------------------------------------------------------ page
def page(
    title: str,
    provenance: Sequence[tuple[str, Markup | str]],
    sections: Sequence[tuple[str, str, Markup | str]],
    intro: Markup | str = "",
) -> str:
    """The whole document: title, provenance list, a table of contents and the sections.

    Parameters
    ----------
    title : str
        Page title (text).
    provenance : sequence of (str, str)
        ``(label, fragment)`` rows of the provenance list (version, configuration hash, command, ...).
    sections : sequence of (str, str, str)
        ``(id, heading, fragment)`` of each section; its heading is text, its body a fragment.
    intro : str
        Paragraph(s) under the title.

    Returns
    -------
    str
        A complete HTML5 document.
    """
    when = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    html = render(
        "page.html.j2", title=title, provenance=provenance, sections=sections, intro=intro, css=Markup(CSS), csp=CSP,
        version=__version__, when=when,
    )  # fmt: skip
    return str(html)


def write_report(path: str | Path, html: str) -> Path:
    """Write ``html`` to ``path`` atomically (a temporary file renamed into place: never half-written).

    Parameters
    ----------
    path : str or Path
        Destination, usually ``<out>/report.html``.
    html : str
        The document.

    Returns
    -------
    Path
        ``path``.
    """
    return atomic_write_text(path, html)
