"""Every module in dexspec/ stays under 400 lines and every function under 80 (issue #20): a reader can hold a module
in mind, and a function fits on a screen.

The allowlists name what was over a limit when this test was written, each with its length then. They may only
shrink: an entry's length is a ceiling (growing past it fails), and an entry that is back within the limit fails
too, so that it is removed from the list.
"""

from __future__ import annotations

import ast
from pathlib import Path

import dexspec

PACKAGE = Path(dexspec.__file__).parent
ROOT = PACKAGE.parent
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 80

#: Modules over MAX_MODULE_LINES, with their length when this test was written (outside the runtime's area).
ALLOWED_MODULES = {}

#: Functions over MAX_FUNCTION_LINES, by module and qualified name, with their length when this test was written.
ALLOWED_FUNCTIONS = {
    ("dexspec/compile/assets/objects/door.py", "build"): 105,  # the door's MJCF, element by element
    ("dexspec/compile/assets/robots/sawyer_dclaw.py", "build"): 105,  # the arm's MJCF, element by element
}


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _name(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _functions(tree: ast.AST, prefix: str = "") -> list[tuple[str, int]]:
    """(qualified name, lines) of every function and method, nested ones included."""
    found = []
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            found.append((prefix + node.name, node.end_lineno - node.lineno + 1))
            found.extend(_functions(node, f"{prefix}{node.name}."))
        elif isinstance(node, ast.ClassDef):
            found.extend(_functions(node, f"{prefix}{node.name}."))
        else:
            found.extend(_functions(node, prefix))
    return found


def _module_lengths() -> dict[str, int]:
    return {_name(path): len(path.read_text().splitlines()) for path in _modules()}


def _function_lengths() -> dict[tuple[str, str], int]:
    lengths = {}
    for path in _modules():
        for name, lines in _functions(ast.parse(path.read_text())):
            lengths[(_name(path), name)] = max(lines, lengths.get((_name(path), name), 0))
    return lengths


def test_every_module_is_under_the_limit():
    too_long = {
        name: lines
        for name, lines in _module_lengths().items()
        if lines > max(MAX_MODULE_LINES, ALLOWED_MODULES.get(name, 0))
    }
    assert too_long == {}, f"modules over {MAX_MODULE_LINES} lines (or past their allowlisted length): split them"


def test_every_function_is_under_the_limit():
    too_long = {
        key: lines
        for key, lines in _function_lengths().items()
        if lines > max(MAX_FUNCTION_LINES, ALLOWED_FUNCTIONS.get(key, 0))
    }
    assert too_long == {}, f"functions over {MAX_FUNCTION_LINES} lines (or past their allowlisted length)"


def test_the_allowlists_only_shrink():
    modules, functions = _module_lengths(), _function_lengths()
    fixed = [name for name in ALLOWED_MODULES if modules.get(name, 0) <= MAX_MODULE_LINES]
    fixed += [f"{p}:{f}" for p, f in ALLOWED_FUNCTIONS if functions.get((p, f), 0) <= MAX_FUNCTION_LINES]
    assert fixed == [], "within the limit now (or gone): remove these from the allowlist"
