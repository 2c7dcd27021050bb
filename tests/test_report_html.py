"""report.html (auvtrack.report_html): escaping, numbers equal to the JSON, every figure embedded, offline, atomic.

The renderer is checked on hand-made summaries (hostile names, None, NaN) and on the real outputs of the three
commands that write a report (``report_outputs.make_reports``), parsed with the standard library's HTML parser.
The same pages in a real browser: ``test_report_browser.py``.
"""

from __future__ import annotations

import base64
import copy
import json
import math
import re
import struct
from html.parser import HTMLParser
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from auvtrack import report_html
from auvtrack.report_html import (
    campaign_report,
    format_value,
    json_pointer,
    reproduce_report,
    resolve_pointer,
    sensitivity_report,
    write_report,
)
from report_outputs import make_reports

EVIL = '<script>alert("x")</script>&"\'/~'


class Page(HTMLParser):
    """Everything the tests look at in a page: tags, attributes, the data-json spans and their text."""

    def __init__(self, html: str) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict[str, str]]] = []
        self.values: list[dict[str, str]] = []
        self.text: list[str] = []
        self._open: list[dict[str, str]] = []
        self.feed(html)
        self.close()

    def handle_starttag(self, tag, attrs):
        a = {k: v or "" for k, v in attrs}
        self.tags.append((tag, a))
        if tag == "span" and "data-json" in a:
            entry = {"json": a["data-json"], "fmt": a["data-fmt"], "text": ""}
            self.values.append(entry)
            self._open.append(entry)
        elif tag == "span":
            self._open.append({})

    def handle_endtag(self, tag):
        if tag == "span" and self._open:
            self._open.pop()

    def handle_data(self, data):
        self.text.append(data)
        for entry in self._open:
            if entry:
                entry["text"] += data

    def images(self) -> list[dict[str, str]]:
        return [a for t, a in self.tags if t == "img"]


def assert_shown_equals(shown: str, value, fmt: str, where: str = "") -> None:
    """``shown`` is the page's text for ``value`` with format ``fmt``: exactly, and as a number to its precision."""
    assert shown == format_value(value, fmt), (where, shown, value, fmt)
    if value is None or isinstance(value, bool | str):
        return
    if fmt.endswith("d"):
        assert int(shown) == value, where
        return
    m = re.fullmatch(r"\+?(\d*)\.(\d+)([gf%])", fmt)
    assert m, fmt
    digits, kind = int(m.group(2)), m.group(3)
    if math.isnan(value):
        assert shown == "nan", where
    elif kind == "g":  # significant digits: relative rounding
        assert math.isclose(float(shown), value, rel_tol=0.5 * 10 ** (1 - digits) * 1.000001), (where, shown, value)
    elif kind == "f":
        assert abs(float(shown) - value) <= 0.5 * 10**-digits * 1.000001, (where, shown, value)
    else:  # percent
        assert abs(float(shown.rstrip("%")) / 100 - value) <= 0.5 * 10 ** -(digits + 2) * 1.000001, (where, shown)


def check_offline(page: Page) -> None:
    """No script, no external resource, no inline event handler; a CSP that forbids loading anything."""
    tags = {t for t, _ in page.tags}
    assert "script" not in tags and "link" not in tags and "iframe" not in tags and "object" not in tags
    for tag, a in page.tags:
        assert not any(k.startswith("on") for k in a), (tag, a)
        for key in ("src", "href"):
            if key in a:
                assert a[key].startswith(("data:", "#")), (tag, a[key][:60])
    csp = [a["content"] for t, a in page.tags if t == "meta" and a.get("http-equiv") == "Content-Security-Policy"]
    assert csp == [report_html.CSP] and "default-src 'none'" in csp[0]


def _png(path: Path, width: int, height: int) -> Path:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width / 50, height / 50), dpi=50)
    fig.add_subplot().plot([0, 1], [1, 0])
    fig.savefig(path)
    return path


def _summary(names=("PID", "FLC")) -> dict:
    """A reproduce summary shaped like summary.json, with awkward values (None, a long name)."""
    ctrl = {n: {"rmse": 0.1234567 * (k + 1), "nrmse": 0.5 if k else None, "tau63": 1.23456, "tau_effective": None,
                "diverged": k == 1} for k, n in enumerate(names)}  # fmt: skip
    draws = {"n_draws": 4, "seed": 9,
             "controllers": {n: {"mean": 0.2 + k, "ci95": [0.1 + k, 0.3 + k], "effort_mean": 0.1,
                                 "activity_mean": 0.01} for k, n in enumerate(names)},
             "pairs": [{"a": names[0], "b": names[1], "mean_difference": -0.012345, "ci95": [-0.02, -0.001],
                        "verdict": f"{names[0]} better"}]}  # fmt: skip
    return {
        "version": "9.9.9",
        "config": {"hash": "ab" * 32, "n_draws": 4, "seed": 9, "scenarios": {"depth": {"hash": "cd" * 32}}},
        "experiments": [{"name": "depth", "section": "5.2", "metric": "depth", "unit": "m", "controllers": ctrl,
                         "paper": {names[1]: 0.333}, "paper_tau": {names[0]: 5.0}, "paper_tau_kind": "tau63",
                         "draws": draws}],
    }  # fmt: skip


# ------------------------------------------------------------------ pointers and formatting
@given(st.lists(st.text(max_size=8) | st.integers(0, 5), max_size=4))
def test_json_pointer_round_trips_any_key(keys):
    doc: object = "leaf"
    for k in reversed(keys):
        doc = [None] * k + [doc] if isinstance(k, int) else {k: doc}
    assert resolve_pointer(doc, json_pointer(*keys)) == "leaf"


def test_format_value():
    assert format_value(None, ".4g") == "-" and format_value(True, "") == "true"
    assert format_value(0.0684766, ".4g") == "0.06848" and format_value(-0.0013, "+.3g") == "-0.0013"


# ------------------------------------------------------------------ escaping
def test_hostile_names_are_escaped_everywhere():
    s = _summary(names=(EVIL, "FLC"))
    html = reproduce_report(s, scenarios={"depth": {"description": EVIL}}, command=f"auvtrack {EVIL}",
                            captions={"depth": EVIL})  # fmt: skip
    page = Page(html)
    check_offline(page)
    assert "<script" not in html and "alert(&quot;x&quot;)" in html
    text = "".join(page.text)
    assert text.count(EVIL) >= 4  # controller cell, verdict pair, verdict text, command: shown as typed
    # the pointers of a name with / and ~ still resolve to the values shown
    for v in page.values:
        assert_shown_equals(v["text"], resolve_pointer(s, v["json"]), v["fmt"], v["json"])
    assert any(EVIL in resolve_pointer(s, v["json"]) for v in page.values if v["fmt"] == "")  # the verdict


def test_campaign_and_sensitivity_pages_escape_spec_and_overrides():
    summary = {"runs": 2, "complete": True, "spec_hash": "ef" * 32, "worst": [],
               "controllers": {EVIL: {"runs": 2, "failed": 0, "diverged": 0, "failure_rate": 0.0,
                                      "metrics": {"m": {k: 1.0 for k in ("mean", "std", "p5", "p25", "p50", "p75",
                                                                          "p95", "max")}}}},
               "paired": [{"a": EVIL, "b": "B", "metric": "m", "pairs": 2, "mean_diff": float("nan"),
                           "ci_low": float("nan"), "ci_high": float("nan")}]}  # fmt: skip
    page = Page(campaign_report(summary, campaign={"name": EVIL, "overrides": {EVIL: EVIL}, "vary": {}}))
    check_offline(page)
    assert "".join(page.text).count(EVIL) >= 4
    assert [v["text"] for v in page.values if v["json"] == "/paired/0/mean_diff"] == ["nan"]
    data = {"version": "1", "config": {"hash": "0" * 64}, "n_draws": 2, "seed": 1, "elapsed_s": 1.0,
            "outcomes": ["survives"], "choices": [{"name": "c", "description": EVIL, "alternatives": [EVIL]}],
            "summary": {"survives": 1}, "by_alternative": {EVIL: {"survives": 1}},
            "experiments": [{"experiment": "speed", "baseline": {"controllers": {"A": {"mean": 1.0, "ci95": [0.5, 2]}}},
                             "variants": [{"label": EVIL, "overrides": {"k": EVIL}, "error": None}]}],
            "table": [{"experiment": "speed", "pair": "A vs B", "baseline": "equivalent",
                       EVIL: "survives"}]}  # fmt: skip
    html = sensitivity_report(data, colours={"survives": 'red"; background: url(x)'})
    page = Page(html)
    check_offline(page)
    assert "".join(page.text).count(EVIL) >= 4 and "url(x)" not in html  # not a colour: not used
    good = Page(sensitivity_report(data, colours={"survives": "#4daf4a"}))
    assert [a["style"] for t, a in good.tags if t == "span" and a.get("class") == "outcome"] == [
        "border-left: 0.7rem solid #4daf4a"
    ]


# ------------------------------------------------------------------ numbers and figures
def test_every_number_of_the_summary_is_shown_and_equal(tmp_path):
    s = _summary()
    page = Page(reproduce_report(s))
    shown = {v["json"]: v for v in page.values}
    for v in page.values:
        assert_shown_equals(v["text"], resolve_pointer(s, v["json"]), v["fmt"], v["json"])
    for i, e in enumerate(s["experiments"]):
        for name in e["controllers"]:
            assert {f"/experiments/{i}/controllers/{name}/rmse", f"/experiments/{i}/controllers/{name}/nrmse",
                    f"/experiments/{i}/draws/controllers/{name}/mean",
                    f"/experiments/{i}/draws/controllers/{name}/ci95/0",
                    f"/experiments/{i}/draws/controllers/{name}/ci95/1"} <= set(shown)  # fmt: skip
        for k in range(len(e["draws"]["pairs"])):
            assert {f"/experiments/{i}/draws/pairs/{k}/{f}" for f in ("mean_difference", "ci95/0", "ci95/1",
                                                                       "verdict")} <= set(shown)  # fmt: skip
    assert shown["/config/hash"]["text"] == "ab" * 32 and shown["/version"]["text"] == "9.9.9"
    assert shown["/experiments/0/controllers/PID/nrmse"]["text"] == "-"  # None
    # a changed summary value changes the page: the cells are read from the summary, not from somewhere else
    s2 = copy.deepcopy(s)
    s2["experiments"][0]["controllers"]["PID"]["rmse"] = 7.654321
    assert {v["json"]: v["text"] for v in Page(reproduce_report(s2)).values}["/experiments/0/controllers/PID/rmse"] \
        == "7.654"  # fmt: skip


def test_every_figure_is_embedded_byte_for_byte(tmp_path):
    files = [_png(tmp_path / "a.png", 200, 100), _png(tmp_path / "b.png", 120, 80)]
    svg = tmp_path / "c.svg"
    svg.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10"><rect width="5" height="5"/></svg>')
    files.append(svg)
    page = Page(reproduce_report(_summary(), figures=files, captions={"a": "first <b>"}))
    imgs = page.images()
    assert [i["data-file"] for i in imgs] == ["a.png", "b.png", "c.svg"]
    for img, f in zip(imgs, files, strict=True):
        mime, b64 = re.fullmatch(r"data:([^;]+);base64,(.+)", img["src"]).groups()
        assert base64.b64decode(b64) == f.read_bytes()
        assert mime == {".png": "image/png", ".svg": "image/svg+xml"}[f.suffix]
        if f.suffix == ".png":
            assert (int(img["width"]), int(img["height"])) == struct.unpack(">II", f.read_bytes()[16:24])
    assert imgs[0]["alt"] == "first <b>"
    with pytest.raises(ValueError, match="cannot embed"):
        report_html.figure_html(tmp_path / "x.gif")


def test_min_text_px_is_the_smallest_drawn_text_and_the_report_keeps_it_legible(tmp_path):
    from matplotlib.figure import Figure

    from auvtrack.figures import MIN_TEXT_KEY, SAVE_DPI, min_text_px, save_figure

    fig = Figure(figsize=(6, 3))
    ax = fig.add_subplot()
    ax.plot([0, 1], [1, 0], label="line")
    ax.set_title("title", fontsize=14)
    ax.legend(fontsize=9)
    ax.tick_params(labelsize=6.5)  # tick labels exist only once drawn: the smallest text here
    hidden = fig.add_axes((0, 0, 0.1, 0.1))
    hidden.set_title("hidden", fontsize=2)
    hidden.set_visible(False)  # a hidden axes shows no text
    assert min_text_px(fig) == pytest.approx(6.5 * SAVE_DPI / 72)
    png = save_figure(fig, tmp_path / "f.png")
    width, height, texts = report_html.png_info(png.read_bytes())
    assert (width, height) == (600 * SAVE_DPI // 100, 300 * SAVE_DPI // 100)
    assert float(texts[MIN_TEXT_KEY]) == pytest.approx(6.5 * SAVE_DPI / 72, abs=0.01)
    img = Page(report_html.figure_html(png, "a caption")).images()[0]
    legible = math.ceil(report_html.LEGIBLE_PX / float(texts[MIN_TEXT_KEY]) * width)
    assert img["data-min-text-px"] == texts[MIN_TEXT_KEY] and img["style"] == f"--legible: {legible}px"
    assert 0 < legible <= width


def test_each_figure_links_to_itself_full_size_with_its_caption(tmp_path):
    files = [_png(tmp_path / "a.png", 200, 100), _png(tmp_path / "b.png", 120, 80)]
    html = reproduce_report(_summary(), figures=files, captions={"a": "What panel a shows, in words."})
    page = Page(html)
    figures = [a["id"] for t, a in page.tags if t == "figure"]
    enlarge = [a["href"] for t, a in page.tags if t == "a" and a.get("class") == "enlarge"]
    assert figures == ["fig-a", "fig-b"] and enlarge == ["#fig-a", "#fig-b"]
    assert [a["href"] for t, a in page.tags if t == "a" and a.get("class") == "close"] == ["#figures-section"] * 2
    # the enlarge link holds the image; the style sheet shows a :target figure fixed, at the image's own size
    assert re.search(r'<a class="enlarge" href="#fig-a"[^>]*><img [^>]*data-file="a.png"', html)
    assert "figure:target" in report_html.CSS and "@media print" in report_html.CSS
    captions = re.findall(r"<figcaption>(.*?)</figcaption>", html, re.S)
    assert captions[0] == "What panel a shows, in words." and captions[1] == "b.png"  # no caption given: its name


def test_static_figures_have_captions_that_describe(tmp_path):
    from auvtrack.plots.paper import STATIC_FIGURES

    html = reproduce_report(_summary(), figures=[_png(tmp_path / "depth.png", 100, 80)],
                            captions={"depth": "Depth steps (Section 5.2)."})  # fmt: skip
    assert re.findall(r"<figcaption>(.*?)</figcaption>", html) == [
        "Depth steps (Section 5.2): every controller&#39;s depth (down) against the reference steps, the pitch and "
        "the depth error over time."
    ]

    for stem in (*STATIC_FIGURES, "pareto"):
        caption = report_html.FIGURE_CAPTIONS[stem]
        assert len(caption) > 60 and stem not in caption and ".png" not in caption
    worst = report_html.campaign_captions(["d/distributions.png", "d/worst_FLC_run12.png"], ["rms_e_speed"])
    assert "rms_e_speed" in worst["distributions"] and "Run 12" in worst["worst_FLC_run12"]
    assert "FLC" in worst["worst_FLC_run12"] and "sensitivity" in report_html.SENSITIVITY_CAPTIONS


def test_no_figures_says_so():
    assert "Figures were not drawn (--no-figures)." in "".join(Page(reproduce_report(_summary())).text)


def test_write_report_is_atomic(tmp_path, monkeypatch):
    target = tmp_path / "report.html"
    write_report(target, "<p>old</p>")

    def broken(self, *args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "write_text", broken)
    with pytest.raises(OSError):
        write_report(target, "<p>new</p>")
    monkeypatch.undo()
    assert target.read_text() == "<p>old</p>" and [p.name for p in tmp_path.iterdir()] == ["report.html"]


# ------------------------------------------------------------------ the commands' real reports
@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    return make_reports(tmp_path_factory.mktemp("reports"))


@pytest.mark.parametrize("name", ["reproduce", "sensitivity", "campaign"])
def test_command_report_matches_its_json_and_embeds_its_figures(reports, name):
    html_file, json_file, fig_dir = reports[name]
    document = json.loads(json_file.read_text())
    page = Page(html_file.read_text())
    check_offline(page)
    assert len(page.values) > 20
    for v in page.values:
        assert_shown_equals(v["text"], resolve_pointer(document, v["json"]), v["fmt"], v["json"])
    figures = sorted(fig_dir.glob("*.png"))
    assert figures and sorted(i["data-file"] for i in page.images()) == [p.name for p in figures]
    for img in page.images():
        assert base64.b64decode(img["src"].split(",", 1)[1]) == (fig_dir / img["data-file"]).read_bytes()
        assert float(img["data-min-text-px"]) > 0  # every figure a command writes records its smallest text
    for caption, img in zip(re.findall(r"<figcaption>(.*?)</figcaption>", html_file.read_text(), re.S),
                            page.images(), strict=True):  # fmt: skip
        assert len(caption) > 40 and img["data-file"] not in caption, caption  # says what it shows, not its name
    assert not list(html_file.parent.glob(".report.html.*"))  # no temporary file left behind
    text = "".join(page.text)
    if name == "reproduce":  # the hashes, the command and the resolved scenario that made the runs
        shown = {v["json"] for v in page.values}
        assert {"/version", "/config/hash", "/config/scenarios/speed/hash"} <= shown
        assert len(document["config"]["hash"]) == 64 and "auvtrack reproduce --only speed --draws 3" in text
        assert '"sample_time": 0.01' in text  # the resolved scenario, in its <details>
        n = len(document["experiments"][0]["controllers"])
        assert sum(v["json"].endswith("/rmse") for v in page.values) == n
        assert sum(v["json"].endswith("/verdict") for v in page.values) == n * (n - 1) // 2
    elif name == "sensitivity":
        assert {"/config/hash", "/summary/survives"} <= {v["json"] for v in page.values}
        assert "fuzzy_mf_width" in text  # the overrides of a variant
    else:
        assert "/spec_hash" in {v["json"] for v in page.values} and "X_udot" in text
        assert "auvtrack campaign report" in text


def test_scenario_hash_follows_the_configuration():
    from auvtrack.experiments import scenario_hash
    from auvtrack.scenarios.loader import load_scenario

    a, b = load_scenario("paper/speed"), load_scenario("paper/speed")
    c = load_scenario("paper/speed", ["simulation.duration=150"])
    assert scenario_hash(a) == scenario_hash(b) != scenario_hash(c)
    assert re.fullmatch(r"[0-9a-f]{64}", scenario_hash(a))
