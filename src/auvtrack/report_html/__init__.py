"""One self-contained ``report.html`` from what a command already wrote: its JSON summary and its figures.

``auvtrack reproduce``, ``auvtrack campaign report`` and ``auvtrack sensitivity`` each write a ``report.html``
beside their JSON and figures (:func:`reproduce_report`, :func:`campaign_report`, :func:`sensitivity_report`,
written atomically by :func:`write_report`). The page holds the results tables with their intervals and verdicts,
every figure (embedded as a ``data:`` URI, so the file is complete on its own) with a caption that says what it
shows, the choices and overrides that made the runs (the resolved scenario or campaign, the command line), the
package version and the configuration hash.

It works offline and cannot do otherwise: no scripts, fonts or style sheets from anywhere (the page has no script
at all, and its Content-Security-Policy allows only inline style and ``data:`` images). One inline style sheet
(``templates/report.css``) reflows at laptop and phone width (wide tables scroll inside their box; a figure is never
shown smaller than its text stays legible at, and opens at full size when selected) and prints every table whole,
figures fitted to the page.

Every number shown from the JSON summary is a ``<span data-json="POINTER" data-fmt="SPEC">`` whose text is
``format(value, SPEC)`` of the value at the JSON Pointer (RFC 6901) ``POINTER`` of that summary ("-" for null), so a
test, or a reader with the developer tools open, can check each cell against the file it came from.

The markup is jinja2 templates (``templates/``, autoescaped; :mod:`.render`); the pieces of a cell are in
:mod:`.cells`, and each report is built by its own module (:mod:`.reproduce`, :mod:`.campaign`,
:mod:`.sensitivity`). This package is a leaf (it imports :mod:`auvtrack.io`, :mod:`auvtrack.figures` and
:mod:`auvtrack._version` only).
"""

from __future__ import annotations

from auvtrack.report_html.campaign import campaign_captions, campaign_report, campaign_verdict
from auvtrack.report_html.cells import attr, format_value, json_pointer, number, resolve_pointer, text
from auvtrack.report_html.render import CSP, CSS, LEGIBLE_PX, MIN_TEXT_KEY, figure_html, page, png_info, write_report
from auvtrack.report_html.reproduce import FIGURE_CAPTIONS, reproduce_report
from auvtrack.report_html.sensitivity import SENSITIVITY_CAPTIONS, sensitivity_report

__all__ = [
    "CSP",
    "CSS",
    "FIGURE_CAPTIONS",
    "LEGIBLE_PX",
    "MIN_TEXT_KEY",
    "REPORT_NAME",
    "SENSITIVITY_CAPTIONS",
    "attr",
    "campaign_captions",
    "campaign_report",
    "campaign_verdict",
    "figure_html",
    "format_value",
    "json_pointer",
    "number",
    "page",
    "png_info",
    "reproduce_report",
    "resolve_pointer",
    "sensitivity_report",
    "text",
    "write_report",
]

REPORT_NAME = "report.html"
