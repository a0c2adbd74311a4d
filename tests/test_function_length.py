"""No function of the four packages is longer than about 80 lines of code without a reason.

A function's code lines are the lines from its first decorator to its last line that hold code:
blank lines, comment-only lines and docstrings (its own and those of functions and classes
nested in it) do not count; a nested function counts towards the function that holds it. A
function may be longer when its docstring says why, with the words "Long because" (for example,
"Long because the phases share a dozen local arrays that a split would thread through six
functions"). The scan reads the files with :mod:`ast`; nothing is imported.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: The packages scanned.
PACKAGES = ("usnet_opt", "solvers", "validation", "reports")

#: The most code lines a function may have without a reason in its docstring.
MAX_CODE_LINES = 80

#: The words that give the reason (matched without regard to case).
REASON_MARKER = "long because"

#: Long functions that a branch is splitting now, as "path::qualified name" (empty since every
#: split of issue 31, point 5 landed). The test fails on an entry whose function is gone or no
#: longer long, so that the list only shrinks.
ALLOWED_LONG: frozenset[str] = frozenset()


def _docstring_lines(node: ast.AST) -> set[int]:
    """Line numbers of the docstrings of ``node`` and of every function and class inside it."""
    lines: set[int] = set()
    for inner in ast.walk(node):
        if isinstance(inner, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and inner.body:
            first = inner.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
                lines.update(range(first.lineno, first.end_lineno + 1))
    return lines


def code_lines(function: ast.FunctionDef | ast.AsyncFunctionDef, source: list[str]) -> int:
    """The code lines of ``function`` in ``source`` (the module's lines), as the module docstring says."""
    skipped = _docstring_lines(function)
    first = min([decorator.lineno for decorator in function.decorator_list] + [function.lineno])
    return sum(
        1
        for number in range(first, function.end_lineno + 1)
        if number not in skipped and source[number - 1].strip() and not source[number - 1].strip().startswith("#")
    )


def long_functions(text: str, path: str) -> dict[str, int]:
    """``"path::qualified name"`` -> code lines, for the functions of module ``text`` over the
    limit whose docstring gives no reason."""
    source = text.splitlines()
    found: dict[str, int] = {}

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                name = f"{prefix}{child.name}"
                count = code_lines(child, source)
                reason = REASON_MARKER in (ast.get_docstring(child) or "").lower()
                if count > MAX_CODE_LINES and not reason:
                    found[f"{path}::{name}"] = count
                visit(child, f"{name}.<locals>.")
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")
            else:
                visit(child, prefix)

    visit(ast.parse(text), "")
    return found


def _scan() -> dict[str, int]:
    found: dict[str, int] = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            found.update(long_functions(path.read_text(encoding="utf-8"), path.relative_to(ROOT).as_posix()))
    return found


def test_no_function_is_over_80_code_lines_without_a_reason():
    found = _scan()
    new = {name: count for name, count in found.items() if name not in ALLOWED_LONG}
    assert not new, (
        f"Functions over {MAX_CODE_LINES} code lines: split them into named steps, or say why in the docstring "
        f"('Long because ...'):\n" + "\n".join(f"  {name}: {count} lines" for name, count in sorted(new.items()))
    )
    stale = sorted(ALLOWED_LONG - set(found))
    assert not stale, "No longer long (or gone): remove from ALLOWED_LONG:\n" + "\n".join(f"  {name}" for name in stale)


def _function(name: str, body_lines: int, *, docstring: str = "One line.", extra: str = "") -> str:
    body = "".join(f"    x{i} = {i}\n" for i in range(body_lines))
    return f'def {name}():\n    """{docstring}"""\n{extra}{body}'


def test_the_count_skips_blank_lines_comments_and_docstrings_and_includes_nested_functions():
    text = (
        "@decorator\n"
        "def outer(a,\n"
        "          b):\n"
        '    """A docstring\n\n    of three lines."""\n'
        "\n"
        "    # a comment\n"
        "    def inner():\n"
        '        """Inner\'s docstring."""\n'
        "        return 1\n"
        '    text = """a string that is not a docstring\n'
        '    counts"""\n'
        "    return inner()\n"
    )
    function = ast.parse(text).body[0]
    # decorator, two signature lines, def inner, its return, two string lines, the return
    assert code_lines(function, text.splitlines()) == 8


def test_the_scan_flags_a_long_function_and_spares_one_with_a_reason_or_at_the_limit():
    at_limit = _function("at_limit", MAX_CODE_LINES - 1)  # the def line and 79 statements
    over = _function("over", MAX_CODE_LINES)
    explained = _function("explained", 2 * MAX_CODE_LINES, docstring="Long because a test says so.")
    method = "class Holder:\n" + "".join("    " + line + "\n" for line in _function("method", MAX_CODE_LINES).splitlines())
    found = long_functions("\n".join([at_limit, over, explained, method]), "m.py")
    assert found == {"m.py::over": MAX_CODE_LINES + 1, "m.py::Holder.method": MAX_CODE_LINES + 1}
