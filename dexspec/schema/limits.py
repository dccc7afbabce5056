"""Bounds on the work one spec file may cost, checked before anything builds a tree from it.

A spec is untrusted text (pasted from an issue, a pull request, a generated sweep). YAML can make a small file
expensive: aliases expand exponentially (a 541-byte "billion laughs" file would hold 9^9 scalars once Hydra copies it
into OmegaConf nodes), deep nesting overflows the recursive composers of PyYAML and pydantic (RecursionError), and a
file of tens of megabytes costs gigabytes as Python objects. So every file is first streamed through the YAML
*event* parser, which keeps an explicit stack and builds nothing: it measures nesting depth and the size the file
would have with every alias expanded, and refuses what is far beyond any real spec (the shipped ones are under
1.5 kB, 6 levels deep and about 150 values) in a few milliseconds, with a one-line reason.
"""

from __future__ import annotations

import functools
from pathlib import Path

import yaml

from dexspec.schema.errors import Problem

MAX_FILE_BYTES = 1 << 20  # 1 MiB: about 700x the largest shipped spec
MAX_DEPTH = 32  # nested mappings/lists; the shipped specs use 6
# Values after alias expansion. OmegaConf and Hydra's merges cost ~0.3 ms of CPU per value, so these bounds are
# what keeps `validate` near a second; the shipped specs have ~150 values in all.
MAX_NODES = 1000  # keys and values in one file
MAX_TOTAL_NODES = 2000  # in all the files one spec composes (its defaults chain)


class InputLimitError(Exception):
    """A file exceeds one of the bounds; ``problem`` says which, where, and the bound."""

    def __init__(self, problem: Problem):
        super().__init__(str(problem))
        self.problem = problem


def file_limit_problem(path: Path, name: str) -> Problem | None:
    """The first bound ``path`` exceeds (size, then depth and expanded size), or None. Cached per file version."""
    return file_limits(path, name)[0]


def file_limits(path: Path, name: str) -> tuple[Problem | None, int]:
    """`file_limit_problem` and the number of values the file expands to (for the bound on a whole spec)."""
    try:
        stat = path.stat()
    except OSError:
        return None, 0  # a missing or unreadable file is reported by whoever reads it
    return _cached_limits(str(path.resolve()), stat.st_mtime_ns, stat.st_size, name)


@functools.lru_cache(maxsize=256)
def _cached_limits(path: str, _mtime_ns: int, size: int, name: str) -> tuple[Problem | None, int]:
    if size > MAX_FILE_BYTES:
        message = f"the file is {size / 2**20:.1f} MiB; spec files are at most {MAX_FILE_BYTES // 2**20} MiB"
        return Problem(message, file=name, line=0), 0
    try:
        with open(path, "rb") as stream:
            data = stream.read(MAX_FILE_BYTES + 1)
    except OSError:
        return None, 0
    return text_limits(data, name)


def text_limit_problem(text: str | bytes, name: str) -> Problem | None:
    """The first bound a YAML text exceeds, or None (see `text_limits`)."""
    return text_limits(text, name)[0]


def text_limits(text: str | bytes, name: str) -> tuple[Problem | None, int]:
    """Depth and alias-expanded size of a YAML text, measured on its event stream (linear time, no recursion).

    Each node's expanded size is known when it ends; an anchor remembers it, and an alias adds it again, so
    ``[*a, *a, *a]`` costs three times ``a`` without ever being built. Syntax errors are left to the real parse,
    which reports them with their position.
    """
    if len(text) > MAX_FILE_BYTES:
        message = f"the text is over {MAX_FILE_BYTES // 2**20} MiB; spec files are at most that"
        return Problem(message, file=name, line=0), 0
    anchors: dict[str, tuple[int, int]] = {}  # anchor -> (expanded size, height) of the node it names
    stack: list[list] = []  # [expanded size so far, height so far, anchor] of each open collection
    total = 0

    def add(size: int, new: int, height: int, mark: yaml.Mark | None) -> Problem | None:
        """Account a finished node of expanded ``size`` and ``height`` (``new`` of its values not counted yet)
        to the collection that holds it."""
        nonlocal total
        if len(stack) + height > MAX_DEPTH:
            return _deep(name, mark)
        if stack:
            stack[-1][0] += size
            stack[-1][1] = max(stack[-1][1], height + 1)
        total += new
        if total > MAX_NODES:
            return _at(
                f"the file expands to more than {MAX_NODES} keys and values (counting what each YAML alias "
                f"'*name' repeats); expected a spec of at most {MAX_NODES}",
                name,
                mark,
            )
        return None

    try:
        events = list(yaml.parse(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)))
    except yaml.YAMLError:
        # libyaml gives up at 1000 flow levels before yielding anything; the pure-Python parser streams, so the
        # depth bound is met first and a real syntax error is left to the position-reporting parse.
        events = yaml.parse(text, Loader=yaml.SafeLoader)
    try:
        for event in events:
            mark, problem = event.start_mark, None
            if isinstance(event, yaml.CollectionStartEvent):
                if len(stack) >= MAX_DEPTH:
                    return _deep(name, mark), total
                stack.append([1, 1, event.anchor])
            elif isinstance(event, yaml.CollectionEndEvent):
                size, height, anchor = stack.pop()
                if anchor is not None:
                    anchors[anchor] = (size, height)
                problem = add(size, 1, height, mark)  # its children were counted as they ended
            elif isinstance(event, yaml.ScalarEvent):
                if event.anchor is not None:
                    anchors[event.anchor] = (1, 0)
                problem = add(1, 1, 0, mark)
            elif isinstance(event, yaml.AliasEvent):
                size, height = anchors.get(event.anchor, (1, 0))
                problem = add(size, size, height, mark)
            if problem is not None:
                return problem, total
    except yaml.YAMLError:
        return None, total
    return None, total


def _deep(name: str, mark: yaml.Mark | None) -> Problem:
    return _at(
        f"nesting is deeper than {MAX_DEPTH} levels (aliases included); expected a spec's mappings and lists",
        name,
        mark,
    )


def _at(message: str, name: str, mark: yaml.Mark | None) -> Problem:
    line, col = (mark.line + 1, mark.column + 1) if mark is not None else (1, 1)
    return Problem(message, file=name, line=line, col=col)


MAX_OVERRIDE_CHARS = 64 * 1024


def override_limit_problem(text: str) -> Problem | None:
    """The same bounds for a command-line override: Hydra's override grammar (ANTLR) and OmegaConf recurse per
    nesting level, so ``+x=[[[[...]]]]`` a few thousand deep would end in a RecursionError traceback."""
    shown = text if len(text) <= 60 else text[:57] + "..."
    if len(text) > MAX_OVERRIDE_CHARS:
        return Problem(f"the override is {len(text)} characters; expected at most {MAX_OVERRIDE_CHARS}", override=shown)
    depth = deepest = 0
    for char in text:
        if char in "[{(":
            depth += 1
            deepest = max(deepest, depth)
        elif char in "]})":
            depth -= 1
    if deepest > MAX_DEPTH:
        return Problem(f"nesting is deeper than {MAX_DEPTH} levels; expected a value such as [1, 2]", override=shown)
    return None
