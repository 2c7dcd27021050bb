"""The report of ``auvtrack sensitivity``: outcome counts, the verdict grid, baseline intervals, overrides."""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from markupsafe import Markup

from auvtrack._version import __version__
from auvtrack.report_html.cells import attr, command_row, hash_span, number, text
from auvtrack.report_html.render import figures_section, page, table

__all__ = ["SENSITIVITY_CAPTIONS", "sensitivity_report"]

_COLOUR = re.compile(r"#[0-9a-fA-F]{3,8}|[a-zA-Z]{3,20}")  # what a colour of a sensitivity cell may be

# what the figure of ``auvtrack sensitivity`` shows (file stem -> caption)
SENSITIVITY_CAPTIONS = {
    "sensitivity": "The verdict grid as one picture: a row per experiment and pair of controllers, a column per "
    "alternative of an open choice, each cell coloured by how that pair's verdict changes from the baseline "
    "(legend at the right).",
}


def sensitivity_report(
    data: Mapping[str, Any],
    *,
    figures: Sequence[str | Path] = (),
    colours: Mapping[str, str] | None = None,
    command: str | None = None,
) -> str:
    """The report of ``auvtrack sensitivity``: outcome counts, the verdict grid, baseline intervals, overrides.

    Parameters
    ----------
    data : mapping
        The report as written to ``sensitivity.json`` (:meth:`auvtrack.sensitivity.SensitivityReport.to_dict`).
    figures : sequence of path
        Figure files to embed.
    colours : mapping, optional
        Outcome -> CSS colour of its cells (:data:`auvtrack.sensitivity.COLOURS`).
    command : str, optional
        The command line.

    Returns
    -------
    str
        The HTML document.
    """
    d = data
    colours = colours or {}
    config = d.get("config") or {}
    prov = [("auvtrack version", number(d, "version", fmt="") if "version" in d else text(__version__))]
    if config:
        prov.append(("configuration hash (SHA-256)", hash_span(number(d, "config", "hash", fmt=""))))
    prov += [
        ("seeded draws", Markup(f"{number(d, 'n_draws', fmt='d')} per comparison, seed {number(d, 'seed', fmt='d')}")),
        ("wall time", Markup(f"{number(d, 'elapsed_s', fmt='.1f')} s")),
    ]
    prov += command_row(command)
    outcomes = list(d["outcomes"])
    counts = table(
        outcomes,
        [[number(d, "summary", o, fmt="d") for o in outcomes]],
        numeric=set(range(len(outcomes))),
        table_id="counts",
        caption="Cells (experiment x pair x alternative) with each outcome.",
    )
    cols = [c for c in d["by_alternative"]]
    brow = [
        [
            text(c),
            *(number(d, "by_alternative", c, o, fmt="d") if o in d["by_alternative"][c] else "0" for o in outcomes),
        ]
        for c in cols
    ]
    by_alt = table(
        ["alternative", *outcomes], brow, numeric=set(range(1, len(outcomes) + 1)), table_id="by-alternative"
    )

    def cell(k: int, col: str) -> str:
        outcome = d["table"][k][col]
        colour = colours.get(outcome)
        colour = colour if colour and _COLOUR.fullmatch(colour) else None  # a colour, never other CSS
        style = attr("style", f"border-left: 0.7rem solid {colour}") if colour else ""
        return Markup(f'<span class="outcome"{style}>{number(d, "table", k, col, fmt="")}</span>')

    grid_cols = [k for k in (d["table"][0] if d["table"] else {}) if k not in ("experiment", "pair", "baseline")]
    grow, gcls, previous = [], [], None
    for k, r in enumerate(d["table"]):
        first = r["experiment"] != previous
        grow.append(
            [
                text(r["experiment"]) if first else "",
                text(r["pair"]),
                number(d, "table", k, "baseline", fmt=""),
                *(cell(k, c) for c in grid_cols),
            ]
        )
        gcls.append("group" if first and previous is not None else "")
        previous = r["experiment"]
    grid = table(
        ["experiment", "pair", "baseline verdict", *grid_cols],
        grow,
        row_classes=gcls,
        table_id="grid",
        caption="Outcome of each pair's verdict under each alternative (n/a: the choice does not apply).",
    )
    colours = {o: c for o, c in colours.items() if _COLOUR.fullmatch(c)}
    legend = Markup("").join(
        Markup(
            f'<li><span style="display:inline-block;width:0.8rem;height:0.8rem;background:{text(c)};'
            f'border:1px solid #999"></span> {text(o)}</li>'
        )
        for o, c in colours.items()
    )
    base_rows = []
    for i, e in enumerate(d["experiments"]):
        for j, ctrl in enumerate(e["baseline"]["controllers"]):
            b = ("experiments", i, "baseline", "controllers", ctrl)
            base_rows.append(
                [
                    text(e["experiment"]) if j == 0 else "",
                    text(ctrl),
                    number(d, *b, "mean"),
                    Markup(f"[{number(d, *b, 'ci95', 0)}, {number(d, *b, 'ci95', 1)}]"),
                ]
            )
    baseline = table(
        ["experiment", "controller", "mean RMSE", "95 % CI"],
        base_rows,
        numeric={2, 3},
        table_id="baseline",
        caption="Baseline (the scenarios as shipped) over the same draws.",
    )
    choice_rows = [
        [Markup(f"<code>{text(c['name'])}</code>"), text(c["description"]), text(", ".join(c["alternatives"]))]
        for c in d["choices"]
    ]
    choices = [table(["choice", "description", "alternatives"], choice_rows, table_id="choices", wrap={1})]
    orow = []
    for e in d["experiments"]:
        for v in e["variants"]:
            over = "; ".join(f"{k} = {json.dumps(x, default=str)}" for k, x in v["overrides"].items())
            orow.append(
                [
                    text(e["experiment"]),
                    text(v["label"]),
                    text(over) if over else "-",
                    text(v["error"]) if v.get("error") else "",
                ]
            )
    choices.append(
        table(
            ["experiment", "alternative", "overrides", "error"],
            orow,
            table_id="overrides",
            caption="The dotted scenario overrides of every variant.",
        )
    )
    sections = [
        ("outcomes", "Outcomes", counts + by_alt),
        (
            "grid-section",
            "Verdict under each open choice",
            grid + Markup(f'<ul class="legend muted">{legend}</ul>') if legend else grid,
        ),
        ("baseline-section", "Baseline intervals", baseline),
        ("figures-section", "Figures", figures_section([Path(p) for p in figures], SENSITIVITY_CAPTIONS)),
        ("choices-section", "Open choices and overrides", Markup("").join(choices)),
    ]
    intro = Markup(
        "<p>How robust is each verdict to the choices the paper leaves open? Every experiment's comparison "
        "re-run with one open choice changed at a time (<code>auvtrack sensitivity</code>).</p>"
    )
    return page("auvtrack sensitivity", prov, sections, intro)
