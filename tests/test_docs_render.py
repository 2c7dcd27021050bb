"""The documentation site as a reader sees it (issue 27): roles rendered as links, each object documented once,
every tutorial and command on the home page, code blocks that fit a 1280 px window.

The built site is the one ``tests/test_docs.py`` builds (``built_site()``, once per test process). The Sphinx roles
of the docstrings are rendered at build time by the Griffe extensions of ``docs/_hooks/griffe_reference.py``; the
code-block width is checked in headless Chromium over CDP (``tests/cdp.py``), skipped without a browser except in
CI (``CI`` set), where a missing browser is a failure.
"""

from __future__ import annotations

import collections
import functools
import http.server
import importlib.util
import logging
import os
import re
import threading
from pathlib import Path

import pytest

from test_docs import DOCS, SRC, TUTORIALS, _mkdocs_config, built_site

# A role as Sphinx writes it, raw in a page: in Markdown source (`:class:` + backtick) or after Markdown turned its
# backticks into <code> (what mkdocstrings printed before the extension).
RAW_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|attr|mod|data|obj|exc|const|type):(?:`|<code>)")


@functools.cache
def _extension():
    spec = importlib.util.spec_from_file_location("griffe_reference", DOCS / "_hooks" / "griffe_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def site() -> Path:
    proc, path = built_site()
    assert proc.returncode == 0, proc.stderr[-5000:]
    return path


def _pages(site: Path, under: str = "") -> dict[str, str]:
    return {str(p.relative_to(site / under)): p.read_text() for p in sorted((site / under).rglob("*.html"))}


# --- the extension on a package of its own --------------------------------------------------------------------------


def test_roles_become_links_to_rendered_objects_and_code_otherwise(tmp_path, caplog):
    import griffe

    pkg = tmp_path / "src" / "pkgx"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text('"""Package: :mod:`pkgx.a`, :func:`lazy`."""\n\n'
                                     "def __getattr__(name):\n    import importlib\n\n"
                                     '    return getattr(importlib.import_module("pkgx.a"), name)\n')  # fmt: skip
    (pkg / "a.py").write_text(
        '"""Module."""\n\n'
        "class Foo:\n"
        '    """A documented class.\n\n    See :meth:`run` and :meth:`Foo.run`.\n    """\n\n'
        "    def run(self):\n"
        '        """Run it."""\n\n'
        "def lazy():\n"
        '    """A lazy export of the package."""\n\n'
        "def undocumented():\n    pass\n\n"
        "def bar():\n"
        '    """Uses :class:`Foo`, :func:`~pkgx.a.bar`, :py:class:`title <pkgx.a.Foo>`, :class:`numpy.ndarray`,\n'
        "    :func:`undocumented`, :class:`Missing`, :func:`_private` and ``:class:`Literal```.\n"
        '    """\n'
    )
    (pkg / "_private.py").write_text("")
    docs = tmp_path / "docs"
    (docs / "reference").mkdir(parents=True)
    (docs / "reference" / "x.md").write_text("::: pkgx\n    options:\n      members: false\n\n::: pkgx.a\n")
    ext = _extension().SphinxRoles(package="pkgx", docs=docs)
    with caplog.at_level(logging.INFO, logger="mkdocs.plugins.griffe_reference"):
        loaded = griffe.load("pkgx", search_paths=[tmp_path / "src"], extensions=griffe.load_extensions(ext))
    bar = loaded["a.bar"].docstring.value
    assert "[`Foo`][pkgx.a.Foo]" in bar  # relative name, found in the module of the docstring
    assert "[`bar`][pkgx.a.bar]" in bar  # ~ shows the last component only
    assert "[`title`][pkgx.a.Foo]" in bar  # :py: prefix and an explicit title
    assert "`ndarray`" not in bar and "`numpy.ndarray`" in bar and "][numpy" not in bar  # external: code
    assert "`undocumented`" in bar and "][pkgx.a.undocumented]" not in bar  # no docstring, no anchor: code
    assert "`Missing`" in bar and "[Missing]" not in bar
    assert "``:class:`Literal```" in bar  # a role inside a literal is text, left alone
    assert loaded["a.Foo"].docstring.value.count("][pkgx.a.Foo.run]") == 2  # class scope, then module scope
    assert "[`lazy`][pkgx.a.lazy]" in loaded.docstring.value  # an export of the package's __getattr__
    assert "[`pkgx.a`][pkgx.a]" in loaded.docstring.value
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "'Missing'" in warnings[0], warnings  # the build reports it (strict: fails)


# --- the built site --------------------------------------------------------------------------------------------------


def test_no_raw_sphinx_role_survives_in_the_built_html(site):
    raw = {name: len(RAW_ROLE.findall(html)) for name, html in _pages(site).items()}
    raw = {name: n for name, n in raw.items() if n}
    assert not raw, f"raw Sphinx roles in the built site: {raw}"


def test_cross_references_resolve_to_links(site):
    pages = _pages(site, "reference")

    def link(page: str, href: str, title: str) -> bool:
        return re.search(rf'<a [^>]*href="{re.escape(href)}"[^>]*>\s*<code>{re.escape(title)}</code>', pages[page])

    # :func:`simulate` in auvtrack/__init__.py: a lazy __getattr__ export, linked to its definition
    assert link("simulate/index.html", "#auvtrack.api.simulate", "simulate")
    # :mod:`auvtrack.model` from the same docstring: to another page
    assert link("simulate/index.html", "../model/#auvtrack.model", "auvtrack.model")
    # :class:`ConfigError` (relative, imported into the module) in auvtrack.campaign.spec
    assert link("campaign/index.html", "../support/#auvtrack.errors.ConfigError", "ConfigError")
    # :mod:`~auvtrack.guidance.row` in auvtrack.guidance.config: the ~ form shows the last component
    assert link("guidance/index.html", "#auvtrack.guidance.row", "row")


def test_each_public_object_is_documented_once(site):
    import griffe

    loader = griffe.GriffeLoader(search_paths=[str(SRC)])
    loader.load("auvtrack")
    loader.resolve_aliases(external=False, implicit=False)
    where = collections.defaultdict(list)
    for name, html in _pages(site, "reference").items():
        for anchor in re.findall(r'id="(auvtrack(?:\.\w+)*)"', html):
            try:
                obj = loader.modules_collection.get_member(anchor)
                canonical = obj.final_target.path if obj.is_alias else obj.path
            except (KeyError, griffe.AliasResolutionError):
                canonical = anchor
            where[canonical].append(f"reference/{name}#{anchor}")
    assert len(where) > 300  # the reference is there (about 800 entries)
    twice = {path: places for path, places in where.items() if len(places) > 1}
    assert not twice, f"objects documented more than once: {dict(list(twice.items())[:10])}"
    assert "auvtrack.gym.env.AuvTrackEnv" in where  # at its definition, not only as auvtrack.gym.AuvTrackEnv


# --- the home page ---------------------------------------------------------------------------------------------------


def _nav_tutorials() -> list[str]:
    for section in _mkdocs_config()["nav"]:
        if isinstance(section, dict) and "Tutorials" in section:
            return [next(iter(entry.values())) if isinstance(entry, dict) else entry for entry in section["Tutorials"]]
    raise AssertionError("mkdocs.yml's nav has no Tutorials section")


def test_the_home_page_lists_every_tutorial():
    tutorials = sorted({f"tutorials/{p.name}" for p in TUTORIALS} | set(_nav_tutorials()))
    home = (DOCS / "index.md").read_text()
    listed = re.findall(r"\]\((tutorials/[\w.-]+\.md)\)", home.split("## Tutorials", 1)[1].split("\n## ", 1)[0])
    missing = [t for t in tutorials if t not in listed]
    assert not missing, f"docs/index.md's Tutorials section does not list {missing}"
    assert len(tutorials) >= 9


def _cli_commands() -> list[str]:
    """Every command path of the ``auvtrack`` typer app (``campaign``, and ``a b`` for a sub-command of a group)."""
    import typer.main

    from auvtrack.cli import app

    out = []

    def walk(group, prefix: str) -> None:
        for name, command in group.commands.items():
            if command.hidden:
                continue
            out.append(prefix + name)
            if hasattr(command, "commands"):  # a group (typer's own click, vendored or not)
                walk(command, prefix + name + " ")

    walk(typer.main.get_command(app), "")
    return out


def test_the_home_page_command_table_lists_every_command():
    commands = _cli_commands()
    assert {"reproduce", "run", "certify", "export-c", "campaign", "list"} <= set(commands)
    home = (DOCS / "index.md").read_text()
    table = home.split("## The command line", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in table.splitlines() if line.startswith("| `auvtrack")]
    first_cells = [line.split(" | ")[0] for line in rows]
    missing = [c for c in commands if not any(re.search(rf"`auvtrack {re.escape(c)}(?=[ `])", x) for x in first_cells)]
    assert not missing, f"docs/index.md's command table has no row for: {missing}"


# --- code blocks in a browser ----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    from cdp import Chromium, find_chromium

    executable = find_chromium()
    if executable is None:
        if os.environ.get("CI"):
            pytest.fail("CI is set but chromium is missing: .ci/run installs it (apt-get install -y chromium)")
        pytest.skip("headless Chromium not installed (Debian: apt-get install chromium)")
    b = Chromium(executable, tmp_path_factory.mktemp("chromium-profile"))
    yield b
    b.close()


@pytest.fixture(scope="module")
def served(site):
    """The built site over HTTP on a free local port (Material's scripts expect a server, not file://)."""
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(site))
    handler.log_message = lambda *args: None  # type: ignore[attr-defined]
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()


_WIDTHS = """[...document.querySelectorAll('.md-content pre')].map((pre, i) => {
  const code = pre.querySelector('code') || pre;  // Material scrolls the <code> inside the <pre>
  const columns = Math.max(...code.textContent.split('\\n').map(line => line.length));
  return {i, columns, scroll: Math.max(code.scrollWidth - code.clientWidth, pre.scrollWidth - pre.clientWidth)};
})"""


def test_no_code_block_scrolls_horizontally_in_a_1280px_window(site, served, browser):
    pages = sorted(str(p.parent.relative_to(site)) for p in site.rglob("index.html") if p.parent.name != "search")
    assert "tutorials/guidance" in pages and "reference/model" in pages
    scrolling, widest = {}, 0
    for page in pages:
        browser.open(f"{served}/{'' if page == '.' else page + '/'}", 1280, 900)
        blocks = browser.evaluate(_WIDTHS)
        widest = max([widest, *(b["columns"] for b in blocks)])
        bad = [b for b in blocks if b["scroll"] > 0]
        if bad:
            scrolling[page] = bad
    assert not scrolling, f"code blocks that scroll at 1280 px (columns, overflow in px): {scrolling}"
    assert widest >= 110  # the check saw the tutorials' wide blocks (ruff's 120 columns), not only short ones
