"""Docstring conventions of the package (GUIDE.md "Conventions": numpydoc, a one-line summary), checked from source.

A small ``ast`` checker instead of ``numpydoc.validate``: numpydoc pulls in Sphinx, imports every object (numba
compilation, the Dask client) and its rule set (See Also, Examples, full stops, ...) is far stricter than what the
package promises. The three rules here are the ones the package does promise:

1. every public function and class (named in the module's ``__all__``, or defined at module level with a name not
   starting with ``_``; public methods of those classes too) has a docstring whose first line is a one-line summary
   (followed by a blank line or the end of the docstring);
2. a public function or method with more than one argument besides ``self``/``cls`` has a numpydoc ``Parameters``
   section (a class with such an explicit ``__init__`` has one in the class or ``__init__`` docstring);
3. no docstring has an orphaned-word line: the damage a bad re-wrap leaves (see :func:`orphaned_lines`).

Every module of the package obeys all three rules; none is exempt.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from pathlib import Path

import auvtrack

PACKAGE_DIR = Path(auvtrack.__file__).resolve().parent
MAX_LINE = 120  # the project's line length (pyproject [tool.ruff])

# numpydoc section headers; inside these, lines at the header's indentation are "name : type" / type lines
NUMPYDOC_SECTIONS = {
    "Parameters",
    "Other Parameters",
    "Returns",
    "Yields",
    "Receives",
    "Raises",
    "Warns",
    "Warnings",
    "Attributes",
    "Methods",
    "See Also",
    "Notes",
    "References",
    "Examples",
}
FREE_TEXT_SECTIONS = {"Notes", "References", "Examples", "Warnings"}
_LIST_ITEM = re.compile(r"^([-*+•]|\d+[.)]|\(?[a-z0-9]\)|#\.)\s")
_RULE_LINE = re.compile(r"[-=~^+*#:|. ]*([-=~^+*#])\1\1[-=~^+*#:|. ]*")  # underline, table border, transition


# --- the checker ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Problem:
    """One docstring defect: where it is, what rule it breaks, which object it belongs to."""

    path: str
    line: int
    rule: str
    name: str
    detail: str

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: [{self.rule}] {self.name}: {self.detail}"


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def orphaned_lines(doc: str, first_line_width: int = 0, max_line: int = MAX_LINE) -> list[int]:
    """Indices of the orphaned-word lines of a raw docstring (its lines as in the source, indentation kept).

    A candidate is a line of one or two words and at most 15 characters right after a long line (>= 60
    characters stripped) of the same paragraph. It is an orphan if

    * it sits at a list item's bullet column under that item's text (the re-wrap lost the hanging indent), or
    * it would have fitted on the previous line within ``max_line`` (so it was not wrapped for want of room) and
      the paragraph goes on after it at the same indentation (a word split off the middle of a paragraph) or it
      closes an inline literal opened on the previous line (a ````literal```` cut in two).

    A short last line of a paragraph is normal wrapping and is not flagged (unless it is one of the last two
    kinds). Never candidates: list items (``*``, ``-``, ``1.``), section headers and underlines, table rows and
    borders, literal blocks (after ``::``), doctest lines, definition-list terms (the next line is indented
    more), and the ``name : type`` / type lines of numpydoc sections (``ndarray`` between two descriptions).

    Parameters
    ----------
    doc : str
        The docstring as written (``ast.Constant.value``), not cleaned: line ``i > 0`` carries its indentation.
    first_line_width : int
        Source columns before the docstring's first character (indentation plus the opening quotes).
    max_line : int
        Line length of the project.

    Returns
    -------
    list of int
        Indices into ``doc.splitlines()``.
    """
    lines = doc.splitlines()
    if not lines:
        return []
    widths = [len(line.rstrip()) for line in lines]
    widths[0] += first_line_width
    indent = [_indent(line) if i else 0 for i, line in enumerate(lines)]
    skip = [False] * len(lines)  # lines that are structure, not paragraph text
    item = [False] * len(lines)  # list-item lines: not candidates, but paragraph text
    field_indent: int | None = None  # indentation of the current numpydoc field section (Parameters, ...)
    literal_indent: int | None = None  # indentation of the paragraph that opened a literal block
    for i, line in enumerate(lines):
        s = line.strip()
        if not s:
            continue
        if literal_indent is not None:
            if indent[i] > literal_indent:
                skip[i] = True
                continue
            literal_indent = None
        nxt = lines[i + 1].strip() if i + 1 < len(lines) else ""
        if s in NUMPYDOC_SECTIONS and set(nxt) == {"-"}:
            field_indent = None if s in FREE_TEXT_SECTIONS else indent[i]
            skip[i] = True
            continue
        item[i] = bool(_LIST_ITEM.match(s))
        if (
            _RULE_LINE.fullmatch(s)
            or s.startswith((">>>", "...", ".. "))
            or (field_indent is not None and indent[i] <= field_indent)
        ):
            skip[i] = True
        if s.endswith("::"):
            literal_indent = indent[i]
    out = []
    for i in range(1, len(lines)):
        s, prev = lines[i].strip(), lines[i - 1].strip()
        if skip[i] or item[i] or skip[i - 1] or not s or len(s) > 15 or len(s.split()) > 2 or len(prev) < 60:
            continue
        fits = widths[i - 1] + 1 + len(s) <= max_line
        nxt_i = i + 1 if i + 1 < len(lines) and lines[i + 1].strip() and not (skip[i + 1] or item[i + 1]) else None
        # the list item this line belongs to, if any: walk up the paragraph over lines indented at least as much
        j = i - 1
        while j > 0 and lines[j].strip() and indent[j] >= indent[i] and not item[j]:
            j -= 1
        in_bullet = item[j] and indent[j] == indent[i]
        if in_bullet or (fits and ((nxt_i is not None and indent[nxt_i] == indent[i]) or prev.count("``") % 2)):
            out.append(i)
    return out


def summary_problem(doc: str) -> str | None:
    """Why a cleaned docstring has no one-line summary, or ``None`` if it has one.

    Parameters
    ----------
    doc : str
        The cleaned docstring (``ast.get_docstring(node, clean=True)``).
    """
    lines = doc.splitlines()
    if not lines or not lines[0].strip():
        return "no summary line"
    if len(lines) > 1 and lines[1].strip():
        return "summary runs over more than one line (no blank line after the first)"
    return None


def has_parameters_section(doc: str) -> bool:
    """Whether a cleaned docstring has a numpydoc ``Parameters`` (or ``Other Parameters``) section."""
    lines = doc.splitlines()
    return any(
        line.strip() in ("Parameters", "Other Parameters") and set(lines[k + 1].strip()) == {"-"}
        for k, line in enumerate(lines[:-1])
    )


def _n_args(fn: ast.FunctionDef | ast.AsyncFunctionDef, method: bool) -> int:
    a = fn.args
    names = [x.arg for x in (*a.posonlyargs, *a.args, *a.kwonlyargs)]
    if method and names and names[0] in ("self", "cls") and not _is_static(fn):
        names = names[1:]
    return len(names)


def _decorators(fn: ast.AST) -> set[str]:
    out = set()
    for d in getattr(fn, "decorator_list", []):
        d = d.func if isinstance(d, ast.Call) else d
        out.add(d.attr if isinstance(d, ast.Attribute) else getattr(d, "id", ""))
    return out


def _is_static(fn: ast.AST) -> bool:
    return "staticmethod" in _decorators(fn)


def _module_all(tree: ast.Module) -> set[str]:
    for node in tree.body:
        targets = (
            node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, ast.AnnAssign) else []
        )
        if any(isinstance(t, ast.Name) and t.id == "__all__" for t in targets) and node.value is not None:
            try:
                return set(ast.literal_eval(node.value))
            except ValueError:
                return set()
    return set()


def check_source(source: str, path: str = "<string>") -> list[Problem]:
    """All docstring problems of one module's source (rules 1-3 of the module doc).

    Parameters
    ----------
    source : str
        Python source of the module.
    path : str
        Name used in the reports.
    """
    tree = ast.parse(source)
    exported = _module_all(tree)
    problems: list[Problem] = []

    def public(name: str) -> bool:
        return name in exported or not name.startswith("_")

    def check_doc_node(node: ast.AST, name: str) -> None:
        body = getattr(node, "body", [])
        if not (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)):
            return
        const = body[0].value
        if not isinstance(const.value, str):
            return
        src_line = source.splitlines()[const.lineno - 1]
        opening = re.match(r"[rRuUbBfF]*(\"\"\"|'\'\'|\"|')", src_line[const.col_offset :])
        width = const.col_offset + (opening.end() if opening else 3)
        for k in orphaned_lines(const.value, width):
            word = const.value.splitlines()[k].strip()
            problems.append(Problem(path, const.lineno + k, "orphan", name, f"orphaned line {word!r}"))

    def check_api(node: ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef, qual: str, method: bool) -> None:
        doc = ast.get_docstring(node, clean=True)
        if doc is None:
            problems.append(Problem(path, node.lineno, "summary", qual, "no docstring"))
        elif (why := summary_problem(doc)) is not None:
            problems.append(Problem(path, node.lineno, "summary", qual, why))
        if isinstance(node, ast.ClassDef):
            init = next((n for n in node.body if isinstance(n, ast.FunctionDef) and n.name == "__init__"), None)
            if init is not None and _n_args(init, True) > 1:
                docs = (doc or "") + "\n" + (ast.get_docstring(init, clean=True) or "")
                if not has_parameters_section(docs):
                    problems.append(Problem(path, node.lineno, "parameters", qual, "__init__ has no Parameters"))
        elif _n_args(node, method) > 1 and not (doc and has_parameters_section(doc)):
            problems.append(Problem(path, node.lineno, "parameters", qual, "no Parameters section"))

    check_doc_node(tree, "<module>")
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            check_doc_node(node, node.name)
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and public(node.name):
            if "overload" not in _decorators(node):
                check_api(node, node.name, method=False)
        elif isinstance(node, ast.ClassDef) and public(node.name):
            check_api(node, node.name, method=False)
            for sub in node.body:
                if (
                    isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef))
                    and not sub.name.startswith("_")
                    and not _decorators(sub) & {"overload", "setter", "deleter"}
                ):
                    check_api(sub, f"{node.name}.{sub.name}", method=True)
    return problems


def package_modules() -> list[Path]:
    """Every module of the installed package (source files under ``src/auvtrack``)."""
    return sorted(p for p in PACKAGE_DIR.rglob("*.py") if "__pycache__" not in p.parts)


def package_problems() -> list[Problem]:
    """Problems of every module of the package, paths relative to the package directory."""
    out = []
    for path in package_modules():
        rel = path.relative_to(PACKAGE_DIR).as_posix()
        out.extend(check_source(path.read_text(encoding="utf-8"), rel))
    return out


# --- the checker can fail: synthetic docstrings ----------------------------------------------------------------
BROKEN = '''
def f(e, ec):
    """Evaluate the rule base.

    Inference: the firing strength of rule (e is A_i and ec is B_j -> out is C_k) of the system
    is
    the minimum of the two input memberships, implication clips C_k at that strength (min), then max.

    * ``support`` (tuple lo, hi): the closed interval outside which the value is 0 (``-inf``/``inf`` if
    unbounded);
    * ``alpha_cut(t)``: the interval where the value is at least ``t``, for the coverage checks of a table.

    Parameters
    ----------
    e, ec : float
        Term centres (peaks), strictly increasing; default evenly spaced, ``centres[0] = lo``, ``centres[6] =
        hi``.
    """
'''

FINE = '''
def f(e, ec):
    """Evaluate the rule base; lists, tables, fields and literal blocks with short lines are not orphans.

    A paragraph may end with a short line after a long one, because the next word did not fit on it at all, no
    room.

    ``FLC``
        the slope box of the compiled law over the input universe, and its vertices as evidence, not as a gate.
    ``DFFL``
        the Jacobian of the compiled law at trim: a static state feedback (plus the reference-rate filters).

    ``diverged``  a run of either controller diverged (non-finite RMSE) on at least one draw, in the variant
                  baseline;
    ``unstable``  the variant makes either controller fail the discrete-time stability gate that it passed in

    * ``sample_time``: controller/simulation sample time, 0.01 s (shipped) -> 0.02 s and 0.05 s (the first
    * short
    * ``derivative_filter``: time constant of the error-rate filter of every compared outer loop (speed,

    Example::

        bank = compile_bank([dkp, dki, dkd], table_size=121)   # what the closed-loop kernel runs, as arrays
        x = 1
        fuzzy.table_error(dkp, 121)             # measured lookup-table error of the bilinear path, a dict

    Parameters
    ----------
    e, ec : float
        Inputs (broadcast together), in the input variables' units; clamped into the universes, per call.
    ec : float
        Inputs (broadcast together), in the input variables' units; clamped into the universes, per call.

    Returns
    -------
    float
        Output in the output variable's units; a float if both inputs are scalars, otherwise an array.
    ndarray
        Output in the output variable's units; a float if both inputs are scalars, otherwise an array.
    """
'''


def test_orphan_rule_flags_each_kind_of_damage():
    problems = [p for p in check_source(BROKEN) if p.rule == "orphan"]
    assert sorted(p.detail for p in problems) == sorted(
        ["orphaned line 'is'", "orphaned line 'unbounded);'", "orphaned line 'hi``.'"]
    )
    assert sorted(p.line for p in problems) == [6, 10, 17]  # source lines of "is", "unbounded);", "hi``."


def test_orphan_rule_has_no_false_alarms_on_lists_tables_fields_and_code():
    assert [p for p in check_source(FINE) if p.rule == "orphan"] == []


def test_orphan_rule_catches_the_pre_repair_fuzzy_text():
    # verbatim excerpt of fuzzy/system.py's module docstring before the issue-10 repair
    broken = (
        '"""Two-input, one-output Mamdani fuzzy systems with rules as data.\n\n'
        "Inference (the paper's Sections 3.2-3.3): the firing strength of rule (e is A_i and ec is B_j -> out is"
        " C_k)\nis\n``w = min(mu_Ai(e), mu_Bj(ec))``; implication clips C_k at ``w`` (min); aggregation is the"
        " max over rules; the\ncrisp output is\n\n"
        '* ``"centroid"``: ``U = int x mu(x) dx / int mu(x) dx`` over the output universe, computed with the\n'
        "trapezoidal\n  rule on a uniform grid of ``resolution`` points (spacing ``h``). Error bound: with"
        " ``g(x) = (x - U) mu(x)``,\n"
        '"""\n'
    )
    got = [p.detail for p in check_source(broken) if p.rule == "orphan"]
    assert got == ["orphaned line 'is'", "orphaned line 'trapezoidal'"]


def test_summary_and_parameters_rules_fail_on_synthetic_code():
    src = '''
__all__ = ["_exported"]

def no_doc(a, b):
    pass

def two_line_summary(a):
    """First half of the summary
    and its second half."""

def no_params(a, b):
    """Summary.

    Returns
    -------
    float
    """

def ok(a, b):
    """Summary.

    Parameters
    ----------
    a, b : ndarray, shape (n,)
        Inputs [m].
    """

def _private(a, b):
    pass

def _exported(a, b):
    """Summary."""

class Box:
    """A box."""

    def __init__(self, lo, hi):
        pass

    def method(self, x):
        """One argument besides self: no Parameters section needed."""

    def wide(self, x, y):
        """Two: needs one."""

    @property
    def size(self):
        return 1
'''
    got = sorted((p.name, p.rule) for p in check_source(src) if p.rule != "orphan")
    assert got == [
        ("Box", "parameters"),
        ("Box.size", "summary"),
        ("Box.wide", "parameters"),
        ("_exported", "parameters"),
        ("no_doc", "parameters"),
        ("no_doc", "summary"),
        ("no_params", "parameters"),
        ("two_line_summary", "summary"),
    ]


# --- the package ------------------------------------------------------------------------------------------------
def test_there_are_modules_to_check():
    rels = {p.relative_to(PACKAGE_DIR).as_posix() for p in package_modules()}
    assert {"fuzzy/system.py", "fuzzy/bank.py", "metrics/__init__.py"} <= rels


def test_no_orphaned_lines_anywhere():
    bad = [str(p) for p in package_problems() if p.rule == "orphan"]
    assert not bad, "orphaned-word lines (re-flow the paragraph):\n" + "\n".join(bad)


def test_public_api_has_summaries_and_parameters():
    bad = [str(p) for p in package_problems() if p.rule != "orphan"]
    assert not bad, "\n".join(bad)
