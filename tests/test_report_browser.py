"""report.html in a real browser: headless Chromium (Debian's ``chromium``) driven over CDP (``tests/cdp.py``).

For each report the commands write (reproduce, sensitivity, campaign report): every image decodes
(``naturalWidth > 0``, at the PNG's own size), every number shown equals the JSON file it came from, nothing but
the file itself and its ``data:`` images is requested, nothing is logged as an error, the page does not overflow
horizontally at laptop (1366 px) or phone (390 px) width (wide tables and figures scroll inside their box), and a
full-page screenshot is saved (``tmp_path``; also into ``$AUVTRACK_TEST_ARTEFACTS`` when set).

At 390 px every figure's smallest text is at least 9 CSS px high (the PNG records the pixel height of its smallest
text; shown width / natural width times that height), every figure is a link that opens it at full size (and closes
again), and no caption is a file name. Printed to PDF (``Page.printToPDF``, A4), every cell of every table is on
paper: the text of a deliberately wide table, extracted with ``pdftotext`` (poppler-utils), holds every cell, and
under print emulation no table is wider than its page.

Without a browser the test is skipped with its reason, except in CI (``CI`` set), where ``.ci/run`` installs
``chromium`` and a missing browser is a failure.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import struct
import subprocess
from pathlib import Path

import pytest

from auvtrack.report_html import LEGIBLE_PX, resolve_pointer, sensitivity_report, write_report
from cdp import Chromium, find_chromium, print_to_pdf
from report_outputs import make_reports
from test_report_html import assert_shown_equals

CHROMIUM = find_chromium()
if CHROMIUM is None:
    if os.environ.get("CI"):
        pytest.fail("CI is set but chromium is missing: .ci/run installs it (apt-get install -y chromium)")
    pytest.skip("headless Chromium not installed (Debian: apt-get install chromium); CI installs it and runs this",
                allow_module_level=True)  # fmt: skip

LAPTOP, PHONE = (1366, 768), (390, 844)

PAGE_STATE = """(async () => {
  const imgs = [...document.images];
  const decoded = await Promise.all(imgs.map(i => i.decode().then(() => true, () => false)));
  const doc = document.documentElement;
  return {
    images: imgs.map((i, k) => ({file: i.dataset.file, w: i.naturalWidth, h: i.naturalHeight, decoded: decoded[k],
                                 shownWidth: i.getBoundingClientRect().width,
                                 minText: i.dataset.minTextPx ? parseFloat(i.dataset.minTextPx) : null,
                                 boxWidth: i.closest('.figure-box').getBoundingClientRect().width,
                                 caption: i.closest('figure').querySelector('figcaption').textContent,
                                 link: i.parentElement.tagName === 'A' ? i.parentElement.getAttribute('href') : null,
                                 figure: i.closest('figure').id})),
    values: [...document.querySelectorAll('[data-json]')].map(e => ({json: e.dataset.json, fmt: e.dataset.fmt,
                                                                    text: e.textContent})),
    scripts: document.scripts.length,
    scrollWidth: doc.scrollWidth, clientWidth: doc.clientWidth,
    title: document.title,
  };
})()"""


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    return make_reports(tmp_path_factory.mktemp("reports"))


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    b = Chromium(CHROMIUM, tmp_path_factory.mktemp("chromium-profile"))
    yield b
    b.close()


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


@pytest.mark.parametrize("name", ["reproduce", "sensitivity", "campaign"])
def test_report_in_headless_chromium(reports, browser, name, tmp_path):
    html, json_file, fig_dir = reports[name]
    document = json.loads(json_file.read_text())
    browser.open(html.resolve().as_uri(), *LAPTOP)
    state = browser.evaluate(PAGE_STATE)

    # every figure of the output folder is in the page and decodes at its own size
    files = sorted(p.name for p in fig_dir.glob("*.png"))
    assert files and sorted(i["file"] for i in state["images"]) == files
    for img in state["images"]:
        assert img["decoded"] and img["w"] > 0 and img["h"] > 0, img
        assert (img["w"], img["h"]) == _png_size(fig_dir / img["file"]), img
        assert 0 < img["shownWidth"] <= LAPTOP[0], img  # scaled into the column, never wider than the window

    # every number shown equals the JSON file (same check as the static test, on what the browser renders)
    assert len(state["values"]) > 20
    for v in state["values"]:
        assert_shown_equals(v["text"], resolve_pointer(document, v["json"]), v["fmt"], v["json"])
    shown = {v["json"] for v in state["values"]}
    assert "/version" in shown or name == "campaign"

    # offline by construction: only the file itself and data: URIs are requested, no script, no error logged
    urls = [e["params"]["request"]["url"] for e in browser.events if e.get("method") == "Network.requestWillBeSent"]
    assert urls and all(u.startswith(("file:", "data:")) for u in urls), urls
    errors = [e["params"]["entry"] for e in browser.events
              if e.get("method") == "Log.entryAdded" and e["params"]["entry"]["level"] == "error"]  # fmt: skip
    assert errors == [] and state["scripts"] == 0

    # reads at laptop width: the page itself never scrolls sideways (tables scroll in their own box)
    assert state["scrollWidth"] <= state["clientWidth"] == LAPTOP[0]
    shot = browser.screenshot(tmp_path / f"{name}-report-{LAPTOP[0]}px.png")
    assert _png_size(shot)[0] == LAPTOP[0] and _png_size(shot)[1] > LAPTOP[1]
    browser.resize(*PHONE)
    narrow = browser.evaluate(PAGE_STATE)
    assert narrow["scrollWidth"] <= narrow["clientWidth"] == PHONE[0]
    # legible on a phone: the smallest text of each figure at >= 9 CSS px (a figure wider than that scrolls in its box)
    for img in narrow["images"]:
        assert img["minText"] and img["shownWidth"] / img["w"] * img["minText"] >= LEGIBLE_PX - 1e-6, img
        assert 0 < img["boxWidth"] <= PHONE[0], img
    # captions say what a figure shows; its file name is not a caption
    for img in narrow["images"]:
        caption = img["caption"].strip()
        assert len(caption) > 40 and img["file"] not in caption and Path(img["file"]).stem != caption, img
    for img in narrow["images"]:
        _check_enlarge(browser, img)
    phone_shot = browser.screenshot(tmp_path / f"{name}-report-{PHONE[0]}px.png")
    keep = os.environ.get("AUVTRACK_TEST_ARTEFACTS")
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
        for p in (shot, phone_shot):
            shutil.copy(p, Path(keep) / p.name)


ENLARGED = """(() => {
  const f = document.getElementById(%s), i = f.querySelector('img'), c = f.querySelector('a.close');
  const r = i.getBoundingClientRect();
  return {hash: location.hash, position: getComputedStyle(f).position, width: r.width, natural: i.naturalWidth,
          closeShown: getComputedStyle(c).display !== 'none', closeHref: c.getAttribute('href')};
})()"""


def _check_enlarge(browser: Chromium, img: dict) -> None:
    """Selecting a figure shows that image at its own pixel size over the page; its close link puts it back."""
    fid = json.dumps(img["figure"])
    assert img["link"] == "#" + img["figure"], img
    browser.evaluate(f"document.getElementById({fid}).querySelector('a.enlarge').click()")
    big = browser.evaluate(ENLARGED % fid)
    assert big["hash"] == "#" + img["figure"] and big["position"] == "fixed", big
    assert big["width"] == big["natural"] == img["w"] and big["closeShown"], big
    browser.evaluate(f"document.getElementById({fid}).querySelector('a.close').click()")
    small = browser.evaluate(ENLARGED % fid)
    assert small["hash"] == big["closeHref"] and small["position"] == "static" and not small["closeShown"], small


# ------------------------------------------------------------------ print
A4_WIDTH_PX = round((8.27 - 2 * 0.5) * 96)  # the printable width of A4 with half-inch margins [CSS px]

TABLES_IN_PRINT = """(() => [...document.querySelectorAll('table')].map(t => ({
  id: t.id, right: t.getBoundingClientRect().right, width: t.scrollWidth,
  box: t.parentElement.clientWidth, overflow: getComputedStyle(t.parentElement).overflowX})))()"""


def _wide_sensitivity() -> dict:
    """A sensitivity page whose verdict grid has 16 alternative columns with long names (far wider than A4)."""
    cols = [f"alternative_number_{k:02d}_with_a_long_name" for k in range(16)]
    rows = [
        {
            "experiment": f"experiment{e}",
            "pair": f"ControllerA{e} vs ControllerB{e}",
            "baseline": "equivalent",
            **{c: ["survives", "flips", "weakens"][(e + k) % 3] for k, c in enumerate(cols)},
        }
        for e in range(6)
    ]
    return {"version": "1", "config": {"hash": "0" * 64}, "n_draws": 2, "seed": 1, "elapsed_s": 1.0,
            "outcomes": ["survives", "flips", "weakens"],
            "choices": [{"name": "choice", "description": "an open choice", "alternatives": cols}],
            "summary": {"survives": 32, "flips": 32, "weakens": 32},
            "by_alternative": {c: {"survives": 2, "flips": 2, "weakens": 2} for c in cols},
            "experiments": [{"experiment": "experiment0", "baseline": {"controllers": {"A": {"mean": 1.0,
                                                                                          "ci95": [0.5, 2]}}},
                             "variants": [{"label": c, "overrides": {"k": 1}, "error": None} for c in cols]}],
            "table": rows}  # fmt: skip


def _squash(s: str) -> str:
    return re.sub(r"\s+", "", s)


@pytest.mark.parametrize("which", ["wide-grid", "reproduce"])
def test_printed_report_holds_every_table_whole(reports, browser, tmp_path, which):
    if which == "wide-grid":
        html = write_report(tmp_path / "report.html", sensitivity_report(_wide_sensitivity()))
    else:
        html = reports["reproduce"][0]
    browser.open(html.resolve().as_uri(), *LAPTOP)
    cells = browser.evaluate("[...document.querySelectorAll('table')].map(t => [...t.rows].map(r => "
                             "[...r.cells].map(c => c.textContent)))")  # fmt: skip
    # under print emulation at the page's width, no table is wider than the page or left in a scrolling box
    browser.resize(A4_WIDTH_PX, 1000)
    browser.send("Emulation.setEmulatedMedia", media="print")
    try:
        tables = browser.evaluate(TABLES_IN_PRINT)
    finally:
        browser.send("Emulation.setEmulatedMedia", media="")
    assert tables and all(t["width"] <= t["box"] and t["right"] <= A4_WIDTH_PX for t in tables), tables
    assert {t["overflow"] for t in tables} == {"visible"}
    pdf = print_to_pdf(browser, tmp_path / f"{which}.pdf")
    assert pdf.read_bytes()[:5] == b"%PDF-"
    pdftotext = shutil.which("pdftotext")
    if pdftotext is None:
        pytest.skip("pdftotext (poppler-utils) is not installed: the PDF's text was not read")
    printed = _squash(subprocess.run([pdftotext, "-raw", str(pdf), "-"], capture_output=True, text=True,
                                     check=True).stdout)  # fmt: skip
    # every cell of every table, header row included, is on paper (cells may wrap: compared without whitespace)
    missing = [c for table in cells for row in table for c in row if _squash(c) and _squash(c) not in printed]
    assert missing == [] and len(cells) >= 2
