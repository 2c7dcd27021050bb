"""The documentation site (mkdocs.yml, docs/): it builds with warnings as errors, and every tutorial runs.

How a tutorial page is executed (one test per page, in a fresh temporary working directory):

* a fenced block with a ``title="NAME"`` attribute (```` ```toml title="my.toml" ````) is written to the file NAME
  before the blocks after it run, and is not executed (a scenario or campaign file the reader copies);
* ```` ```python ```` blocks run in order in one namespace per page; their ``assert`` lines are the page's claims;
* ```` ```bash ```` blocks: every line is an ``auvtrack ...`` command (``\\`` continues a line, ``#`` starts a
  comment, ``$NAME`` is the environment variable a python block of the page set), run through the console entry
  point :func:`auvtrack.cli.main` in-process; it must exit 0 unless the line ends with a comment
  ``# exits with code N``;
* ```` ```console ```` blocks: lines starting with ``$ auvtrack`` are commands as above; the lines after a
  command are output it must print (each line, with runs of spaces collapsed, must occur in one line of what it
  printed on stdout or stderr; a line ``...`` stands for anything);
* every other block (``py``, ``sh``, ``text``, ``json``, ``toml`` without a title, ...) is shown, not run: ``py``
  and ``sh`` are for code that needs what a test cannot have (a remote cluster, an install step).

So a tutorial states nothing that the test suite does not check, and stays cheap: short runs
(``--set simulation.duration=...``), few draws, small campaigns.
"""

from __future__ import annotations

import atexit
import functools
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
SRC = ROOT / "src"
TUTORIALS = sorted((DOCS / "tutorials").glob("*.md"))

_FENCE = re.compile(
    r"^(?P<indent>[ \t]*)(?P<fence>`{3,})(?P<lang>[\w+-]*)[ \t]*(?P<attrs>[^\n`]*)\n"  # opening fence
    r"(?P<body>.*?)^(?P=indent)(?P=fence)[ \t]*$",  # body, closing fence at the same indentation
    re.M | re.S,
)
_TITLE = re.compile(r'title="([^"]+)"')
_EXIT = re.compile(r"#\s*exits with code (\d+)\s*$")


@dataclass(frozen=True)
class Block:
    """One fenced code block of a page: language, ``title`` attribute, body (dedented), first body line."""

    lang: str
    title: str | None
    body: str
    line: int


def blocks(text: str) -> list[Block]:
    """The fenced code blocks of a markdown text, in order (indented fences, e.g. in admonitions, too)."""
    out = []
    for m in _FENCE.finditer(text):
        title = _TITLE.search(m["attrs"])
        line = text.count("\n", 0, m.start("body")) + 1
        out.append(Block(m["lang"], title[1] if title else None, textwrap.dedent(m["body"]), line))
    return out


def commands(body: str, prompt: str = "") -> list[tuple[str, list[str], int]]:
    """``(command line, expected output lines, expected exit code)`` of a bash (``prompt=""``) or console block."""
    out: list[tuple[str, list[str], int]] = []
    pending = ""
    for raw in body.splitlines():
        line = raw.rstrip()
        if pending:
            line, pending = pending + " " + line.strip(), ""
        if line.endswith("\\"):
            pending = line[:-1].rstrip()
            continue
        if prompt and not line.startswith(prompt):
            if out and line.strip():
                out[-1][1].append(line)
            continue
        cmd = line[len(prompt) :].strip()
        if not cmd or cmd.startswith("#"):
            continue
        code = _EXIT.search(cmd)
        out.append((cmd, [], int(code[1]) if code else 0))
    assert not pending, f"a command ends with a line continuation: {pending!r}"
    return out


def _squash(s: str) -> str:
    return " ".join(s.split())


@pytest.fixture
def run_cli(monkeypatch, capsys):
    """Run one ``auvtrack ...`` command line in-process; returns (exit code, stdout + stderr)."""
    from auvtrack.cli import main

    def call(command: str) -> tuple[int, str]:
        argv = [os.path.expandvars(arg) for arg in shlex.split(command, comments=True)]  # $VAR from the page
        assert argv and argv[0] == "auvtrack", f"not an auvtrack command (show it in an sh block): {command!r}"
        monkeypatch.setattr(sys, "argv", argv)
        with pytest.raises(SystemExit) as info:
            main()
        captured = capsys.readouterr()
        code = info.value.code
        return (0 if code is None else int(code)), captured.out + captured.err

    return call


def execute_page(page: Path, run_cli) -> dict:
    """Run the blocks of one tutorial page in the current directory (see the module doc); returns the namespace."""
    namespace: dict = {"__name__": "__tutorial__"}
    executed = 0
    for block in blocks(page.read_text()):
        where = f"{page.relative_to(ROOT) if page.is_relative_to(ROOT) else page}:{block.line}"
        if block.title is not None:
            Path(block.title).write_text(block.body)
        elif block.lang == "python":
            code = "\n" * (block.line - 1) + block.body  # compiled as the page itself: tracebacks show its lines
            exec(compile(code, str(page), "exec"), namespace)
            executed += 1
        elif block.lang in ("bash", "console"):
            for cmd, expected, want in commands(block.body, "$ " if block.lang == "console" else ""):
                code, printed = run_cli(cmd)
                assert code == want, f"{where}: `{cmd}` exited {code}, expected {want}:\n{printed[-3000:]}"
                lines = [_squash(x) for x in printed.splitlines()]
                for exp in expected:
                    if exp.strip() == "...":
                        continue
                    assert any(_squash(exp) in x for x in lines), (
                        f"{where}: `{cmd}` did not print {exp.strip()!r}; it printed:\n{printed[-3000:]}"
                    )
            executed += 1
    assert executed, f"{page.name}: no executed block"
    return namespace


# --- the executor itself ------------------------------------------------------------------------------------------


def test_blocks_and_commands_are_parsed_as_the_pages_use_them():
    text = (
        "intro\n\n```toml title=\"a.toml\"\nname = 'a'\n```\n\n!!! note\n    ```python\n    x = 1\n    ```\n\n"
        "```console\n$ auvtrack certify a.toml \\\n    -c PID  # exits with code 1\nPID in a (UNSTABLE):\n...\n```\n"
        "```py\nnot run\n```\n"
    )
    found = blocks(text)
    assert [(b.lang, b.title) for b in found] == [("toml", "a.toml"), ("python", None), ("console", None), ("py", None)]
    assert found[1].body == "x = 1\n" and found[1].line == 9
    assert commands(found[2].body, "$ ") == [
        ("auvtrack certify a.toml -c PID  # exits with code 1", ["PID in a (UNSTABLE):", "..."], 1)
    ]
    assert commands("# a comment\nauvtrack list\n\nauvtrack run x.toml \\\n  --draws 0\n") == [
        ("auvtrack list", [], 0),
        ("auvtrack run x.toml --draws 0", [], 0),
    ]


def test_a_wrong_claim_in_a_page_fails(tmp_path, monkeypatch, run_cli):
    page = tmp_path / "page.md"
    page.write_text("```console\n$ auvtrack list\npaper/speed\nno such scenario line\n```\n")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(AssertionError, match="did not print 'no such scenario line'"):
        execute_page(page, run_cli)
    page.write_text("```python\nassert 1 + 1 == 3, 'the claim'\n```\n")
    with pytest.raises(AssertionError, match="the claim"):
        execute_page(page, run_cli)


# --- the tutorials ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("page", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_tutorial_runs_and_its_claims_hold(page, tmp_path, monkeypatch, run_cli):
    monkeypatch.chdir(tmp_path)
    environ = dict(os.environ)
    try:
        execute_page(page, run_cli)
    finally:  # a page may set variables for its commands (campaign.md: SCHEDULER)
        os.environ.clear()
        os.environ.update(environ)


# --- the site -----------------------------------------------------------------------------------------------------


def _nav_pages(nav) -> list[str]:
    if isinstance(nav, str):
        return [nav]
    if isinstance(nav, dict):
        return [p for v in nav.values() for p in _nav_pages(v)]
    return [p for item in nav for p in _nav_pages(item)]


def _mkdocs_config() -> dict:
    import yaml

    class Loader(yaml.SafeLoader):  # mkdocs.yml may use !!python/name tags (e.g. pymdownx fences): keep them opaque
        pass

    Loader.add_multi_constructor("tag:yaml.org,2002:python/", lambda loader, suffix, node: None)
    return yaml.load((ROOT / "mkdocs.yml").read_text(), Loader=Loader)


def test_every_page_is_in_the_nav_and_every_tutorial_is_executed():
    nav = set(_nav_pages(_mkdocs_config()["nav"]))
    pages = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md") if not p.relative_to(DOCS).parts[0].startswith("_")}
    assert pages == nav, (
        f"pages not in the nav: {sorted(pages - nav)}; nav entries without a page: {sorted(nav - pages)}"
    )
    assert {f"tutorials/{p.name}" for p in TUTORIALS} <= nav
    assert len(TUTORIALS) >= 5


def _source_files() -> list[Path]:
    """The package's modules: those git tracks (a module still being written is not yet due), else every file."""
    proc = subprocess.run(["git", "ls-files", "src/auvtrack"], capture_output=True, text=True, cwd=ROOT)
    tracked = [ROOT / f for f in proc.stdout.split() if f.endswith(".py")] if proc.returncode == 0 else []
    return tracked or list((SRC / "auvtrack").rglob("*.py"))


def _public_modules() -> set[str]:
    out = set()
    for path in _source_files():
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        if not any(p.startswith("_") for p in parts):
            out.add(".".join(parts))
    return out


def test_the_api_reference_covers_every_public_module():
    documented = set()
    for page in (DOCS / "reference").glob("*.md"):
        documented |= set(re.findall(r"^::: ([\w.]+)", page.read_text(), re.M))
    missing = _public_modules() - documented
    assert not missing, f"add a `::: MODULE` line to a page of docs/reference/ for: {sorted(missing)}"
    assert not documented - _public_modules(), "a reference page names a module that does not exist"


@functools.cache
def built_site() -> tuple[subprocess.CompletedProcess, Path]:
    """``mkdocs build --strict`` of the site, once per test process (tests/test_docs_render.py reads it too)."""
    site = Path(tempfile.mkdtemp(prefix="auvtrack-site-"))
    atexit.register(shutil.rmtree, site, ignore_errors=True)
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}  # mkdocs-material's banner about MkDocs 2.0, not a warning
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site), "--config-file",
         str(ROOT / "mkdocs.yml")],
        capture_output=True, text=True, cwd=ROOT, env=env, timeout=300,
    )  # fmt: skip
    return proc, site


def test_the_site_builds_strictly_with_the_api_reference_and_the_figures():
    proc, site = built_site()
    assert proc.returncode == 0, proc.stderr[-5000:]
    assert "WARNING" not in proc.stderr, proc.stderr[-5000:]
    simulate = (site / "reference" / "simulate" / "index.html").read_text()
    for anchor in ("auvtrack.api.simulate", "auvtrack.api.simulate_all", "auvtrack.sim.result.Result"):
        assert f'id="{anchor}"' in simulate, anchor
    # numpydoc sections rendered as sections (docstring_style numpy), not as literal underlined text
    assert "Parameters:" in simulate or ">Parameters<" in simulate
    assert "----------" not in simulate
    for figure in (DOCS / "figures").glob("*.png"):
        assert (site / "figures" / figure.name).is_file(), figure.name
    for page in TUTORIALS:
        assert (site / "tutorials" / page.stem / "index.html").is_file(), page.name
