"""Griffe extensions of the API reference: Sphinx roles rendered as autorefs links, each object documented once.

``SphinxRoles`` rewrites ``:class:`X```, ``:func:`~a.b``` and the other Python-domain roles.

Why at build time, in a Griffe extension: the package's docstrings use Sphinx/numpydoc roles (hundreds of them,
edited by many hands), and mkdocstrings renders Markdown, where a role is raw text. Rewriting each docstring's
``value`` after the package is loaded (``on_package``: every module and alias is known then, so a relative name is
resolved as Sphinx would, innermost scope first) turns each role into an autorefs cross-reference
``[`X`][full.path]`` before mkdocstrings parses the docstring, and leaves the sources alone.

A role's target is looked up in the scopes of the docstring (object, class, module, packages, outwards), then as an
absolute path, then (a lazy ``__getattr__`` export, a name from a sibling module) as the one object of that name
that the enclosing package's ``__getattr__`` imports or defines. It becomes a link only when the site renders the
target (a module with a ``:::`` line in docs/reference/, or a public object with a docstring of a module shown
with its members), so autorefs never sees a reference it cannot map. Any other target is rendered as code:
external names (``numpy.ndarray``, ``gymnasium.Env``: no inventory on an offline build) silently; a name of the
package that is not rendered (no docstring, private) with an INFO line; a name that resolves nowhere (a typo, a
renamed object) with a WARNING, which ``mkdocs build --strict`` turns into a failed build.

``DocumentOnce`` hides a module's re-export of an object (``from .env import AuvTrackEnv`` listed in ``__all__``)
when the object is rendered where it is defined, so each object has one entry and one anchor in the reference;
references to the re-exported name resolve to the definition. A re-export of an object that has no entry of its
own (defined in a private module) stays: it is then the only one.

Both are configured in ``mkdocs.yml`` under ``plugins.mkdocstrings.handlers.python.options.extensions`` (a path
relative to the config file).
"""

from __future__ import annotations

import builtins
import logging
import re
from pathlib import Path
from typing import Any

import griffe

# A logger under "mkdocs." so that mkdocs counts its warnings (``--strict``) and shows them with the build's.
_log = logging.getLogger("mkdocs.plugins.griffe_reference")

ROLES = ("class", "func", "meth", "attr", "mod", "data", "obj", "exc", "const", "type")
"""Python-domain roles rewritten; ``:py:class:`` and the other ``:py:`` forms are accepted too."""

# One alternation, scanned left to right, so a role written inside a literal (``:class:`X```, a fenced block) is
# consumed as part of the literal and left alone; only a role outside literals is rewritten.
_TOKEN = re.compile(
    r"(?P<fence>^[ \t]*(?P<ticks>`{3,}|~{3,}).*?^[ \t]*(?P=ticks)[ \t]*$)"  # fenced code block
    r"|(?P<literal>(?P<lt>`{2,})(?:(?!(?P=lt)).)+?(?P=lt))"  # ``literal`` (RST double backticks)
    r"|(?P<role>:(?:py:)?(?P<name>" + "|".join(sorted(set(ROLES))) + r"):`(?P<content>[^`]+)`)",
    re.M | re.S,
)
_EXPLICIT = re.compile(r"^(?P<title>.*?)\s*<(?P<target>[^<>]+)>$", re.S)  # :func:`title <target>`

DOCS = Path(__file__).resolve().parent.parent
_DIRECTIVE = re.compile(r"^::: *(?P<id>[\w.]+)[ \t]*\n(?P<opts>(?:[ \t]+.*\n?)*)", re.M)


def reference_directives(docs: Path = DOCS) -> dict[str, bool]:
    """``{module: shown with its members}`` of the ``:::`` lines of the reference pages (``members: false``: not)."""
    out = {}
    for page in sorted((docs / "reference").glob("*.md")):
        for m in _DIRECTIVE.finditer(page.read_text()):
            out[m["id"]] = not re.search(r"^\s*members:\s*false\s*$", m["opts"], re.M)
    return out


def _final(obj: Any) -> Any:
    """The object an alias finally points to, or None when it cannot be resolved (an external package)."""
    try:
        return obj.final_target if obj.is_alias else obj
    except (griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None


def rendered(obj: Any, directives: dict[str, bool]) -> bool:
    """Whether the site shows ``obj`` (not an alias) with an anchor, under mkdocs.yml's options (filters ``!^_``)."""
    if any(p.startswith("_") for p in obj.path.split(".")):
        return False
    if obj.is_module:
        return obj.path in directives  # a module new to the package has no page until one names it
    parent = obj.parent
    if parent is None or (parent.is_module and not directives.get(parent.path, False)):
        return False
    return bool(obj.has_docstring) and rendered(parent, directives)


class SphinxRoles(griffe.Extension):
    """Rewrite the Sphinx roles of every docstring of a loaded package into autorefs links (see the module doc).

    Parameters
    ----------
    package : str
        The package whose objects are rendered by the site; references into it are checked, others are external.
    docs : str or Path, optional
        The docs directory whose ``reference/*.md`` pages say what is rendered (default: this file's ``docs/``).
    """

    def __init__(self, package: str = "auvtrack", docs: str | Path | None = None) -> None:
        super().__init__()
        self.package = package
        self.directives = reference_directives(Path(docs) if docs else DOCS)
        self.counts = {"linked": 0, "external": 0, "not rendered": 0, "unresolved": 0}

    # --- the hook -------------------------------------------------------------------------------------------------

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        if pkg.name != self.package:
            return
        self.collection = loader.modules_collection
        for obj in self._walk(pkg):
            if obj.docstring is not None and ":" in obj.docstring.value:
                obj.docstring.value = self.rewrite(obj.docstring.value, obj)
        counts = ", ".join(f"{v} {k}" for k, v in self.counts.items())
        _log.info("Sphinx roles in %s's docstrings: %s", pkg.name, counts)

    def _walk(self, obj: griffe.Object):
        yield obj
        for member in obj.members.values():
            if not member.is_alias:  # an alias's docstring is its target's, rewritten where it is defined
                yield from self._walk(member)

    # --- rewriting ------------------------------------------------------------------------------------------------

    def rewrite(self, text: str, where: griffe.Object) -> str:
        """``text`` with each role outside a literal replaced by a link or by code (see the module doc)."""

        def replace(m: re.Match) -> str:
            if not m["role"]:
                return m[0]
            content = m["content"].strip()
            explicit = _EXPLICIT.match(content)
            if explicit:
                title, target = explicit["title"], explicit["target"].strip()
            else:
                target = content
                title = content.lstrip("~.")
                if content.startswith("~"):
                    title = title.rsplit(".", 1)[-1]
            target = target.lstrip("~")
            path = self.resolve(target, where)
            return f"[`{title}`][{path}]" if path else f"`{title}`"

        return _TOKEN.sub(replace, text)

    def resolve(self, target: str, where: griffe.Object) -> str | None:
        """The rendered path ``target`` names, seen from ``where``; None (and the reason logged) when there is none."""
        name = target.removesuffix("()").lstrip(".")
        found = None
        scope = where
        while scope is not None and found is None:  # Sphinx's order: innermost scope first, then outwards
            found = self._lookup(f"{scope.path}.{name}")
            scope = scope.parent
        if found is None:
            found = self._lookup(name)  # an absolute path
        if found is None and "." not in name:
            found = self._search(name, where)
        at = f"{where.relative_filepath}:{where.docstring.lineno if where.docstring else where.lineno}"
        if found is None:
            if name.split(".")[0] == self.package or ("." not in name and not hasattr(builtins, name)):
                self.counts["unresolved"] += 1
                _log.warning("%s: a Sphinx role names %r, which is no object of %s", at, target, self.package)
            else:
                self.counts["external"] += 1
            return None
        obj = _final(found)
        if obj is None or obj.package.name != self.package:
            self.counts["external"] += 1
            return None
        if not rendered(obj, self.directives):
            self.counts["not rendered"] += 1
            _log.info("%s: %r (%s) has no entry in the API reference; shown as code", at, target, obj.path)
            return None
        self.counts["linked"] += 1
        return obj.path

    def _search(self, name: str, where: griffe.Object) -> griffe.Object | None:
        """The one object called ``name`` defined in the package that holds ``where`` (its subpackages included).

        Griffe cannot see a lazy export (a name of ``__all__`` that a module-level ``__getattr__`` imports on first
        use, as ``auvtrack.simulate``), nor does a docstring always import what it names from a sibling module; a
        reader means the one object of that name nearby. Two or more candidates are ambiguous: none is taken.
        """
        module = where if where.is_module else where.module
        while module is not None:  # a lazy export: the modules that the module's `__getattr__` imports by name
            getattr_ = module.members.get("__getattr__")
            if getattr_ is not None and getattr_.is_function:
                for imported in re.findall(r"[\"']([\w.]+)[\"']", getattr_.source):
                    if (found := self._lookup(f"{imported}.{name}")) is not None:
                        return found
            module = module.parent
        package = where if where.is_package else where.module
        while not package.is_package and package.parent is not None:
            package = package.parent
        found = [obj for obj in self._defined(package) if obj.name == name]
        return found[0] if len(found) == 1 else None

    def _defined(self, obj: griffe.Object):
        for member in obj.members.values():
            if not member.is_alias:
                yield member
                yield from self._defined(member)

    def _lookup(self, path: str) -> griffe.Object | griffe.Alias | None:
        try:
            return self.collection.get_member(path)
        except (KeyError, ValueError, griffe.AliasResolutionError, griffe.CyclicAliasError):
            return None


class DocumentOnce(griffe.Extension):
    """Hide the re-exports of objects that the reference renders where they are defined (see the module doc).

    Parameters
    ----------
    package : str
        The package whose modules' re-exports are examined.
    docs : str or Path, optional
        The docs directory whose ``reference/*.md`` pages say what is rendered (default: this file's ``docs/``).
    """

    def __init__(self, package: str = "auvtrack", docs: str | Path | None = None) -> None:
        super().__init__()
        self.package = package
        self.directives = reference_directives(Path(docs) if docs else DOCS)

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        if pkg.name != self.package:
            return
        hidden = 0
        for module in self._modules(pkg):
            for member in module.members.values():
                if not member.is_alias or member.inherited:
                    continue
                target = _final(member)
                if target is None or target.is_module or target.package.name != self.package:
                    continue
                if target.path != member.path and rendered(target, self.directives):
                    member.public = False  # mkdocstrings renders an imported member only when it is public
                    hidden += 1
        _log.info("%d re-exports in %s hidden: each object is documented where it is defined", hidden, pkg.name)

    def _modules(self, module: griffe.Module):
        yield module
        for member in module.members.values():
            if not member.is_alias and member.is_module:
                yield from self._modules(member)
