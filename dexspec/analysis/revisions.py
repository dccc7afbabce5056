"""``SPEC@REV`` arguments of `dexspec diff`: where the spec ends and the git revision begins, and which commit it is.

A revision is user input that ends up on git's command line; resolving it to a commit id first (with
``--end-of-options``) means nothing typed after '@' can be read by git as an option.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

from dexspec.analysis.runs import folder_error


def split_spec_rev(arg: str) -> tuple[str, str]:
    """``SPEC@REV`` -> (SPEC, REV), split at the '@' that ends the spec's file name, not the last one: git
    revisions contain '@' themselves (``HEAD@{1}``, ``main@{yesterday}``, ``@{u}``). The first split whose left
    part is an existing file wins, else the first whose left part ends in .yaml, else the first '@'."""
    splits = [i for i, c in enumerate(arg) if c == "@" and 0 < i < len(arg) - 1]
    for i in splits:
        if Path(arg[:i]).is_file():
            return arg[:i], arg[i + 1 :]
    for i in splits:
        if arg[:i].endswith((".yaml", ".yml")):
            return arg[:i], arg[i + 1 :]
    i = splits[0] if splits else arg.index("@")
    return arg[:i], arg[i + 1 :]


def commit_of(cwd: Path, spec: str, rev: str) -> str:
    """The commit id ``rev`` names. Checked first so that nothing the user typed after '@' reaches git as an
    option (``@-z``, ``@--output=FILE``): every later git command gets this hexadecimal id instead."""
    if not rev or rev.startswith("-") or any(c.isspace() or c == "\0" for c in rev):
        raise folder_error(
            f"{spec}@{rev}", f"'{rev}' is not a git revision; expected e.g. HEAD, HEAD~1, a tag or a commit id"
        )
    result = subprocess.run(
        ["git", "rev-parse", "--verify", "--quiet", "--end-of-options", f"{rev}^{{commit}}"],
        cwd=cwd,
        capture_output=True,
    )
    commit = result.stdout.decode(errors="replace").strip()
    if result.returncode != 0 or not commit:
        raise folder_error(
            f"{spec}@{rev}",
            f"no commit '{rev}' in this git repository; expected e.g. HEAD, HEAD~1, a tag or a commit id",
        )
    return commit
