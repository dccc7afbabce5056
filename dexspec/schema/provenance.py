"""Where each value of a composed spec came from: file, line and column, or a command-line override.

Hydra composes a spec from several files (the primary config, the specs it includes, config-group files such as
``reward/valve.yaml``) plus overrides, and the composed dict has lost every position. Here each source file is parsed
again with PyYAML's node API (nodes carry marks), and the files are replayed in Hydra's merge order with OmegaConf's
semantics (mappings merge, lists and scalars replace), so every dotted path maps to the file position that set it
last. Errors are then reported at that position.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

from dexspec.schema.errors import Problem

Path_ = tuple[str | int, ...]


@dataclass(frozen=True)
class Source:
    """Where one value was set. ``kind``: mapping, sequence or scalar (what the YAML node was)."""

    kind: str
    file: str | None = None
    line: int = 1  # 1-based, of the value
    col: int = 1
    key_line: int | None = None  # of the mapping key that holds the value (None for list items)
    key_col: int | None = None
    override: str | None = None


def display_name(path: Path) -> str:
    """The path relative to the working directory when it lies below it (shorter messages), else absolute."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def parse_file(path: Path) -> tuple[yaml.Node | None, list[Problem]]:
    """Compose ``path`` into a YAML node tree; syntax errors and duplicate keys become problems with positions.

    Cached per (file, modification time, size, working directory): one check reads each file once although both
    the syntax pass and the position map need it.
    """
    try:
        stat = path.stat()
        key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size, str(Path.cwd()))
    except OSError:
        return _parse_file(path)
    return _cached_parse(key, path)


@functools.lru_cache(maxsize=256)
def _cached_parse(key: tuple[str, int, int, str], path: Path) -> tuple[yaml.Node | None, list[Problem]]:
    return _parse_file(path)


def _parse_file(path: Path) -> tuple[yaml.Node | None, list[Problem]]:
    from dexspec.schema.limits import file_limit_problem

    name = display_name(path)
    too_much = file_limit_problem(path, name)  # before building any tree: see limits.py
    if too_much is not None:
        return None, [too_much]
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        return None, [Problem(f"cannot read the file: {exc}", file=name, line=1, col=1)]
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except RecursionError:  # limits.py bounds the depth; this is the last line of defence
        return None, [Problem("invalid YAML: nested too deeply", file=name, line=1, col=1)]
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        what = exc.problem or "invalid YAML"
        if exc.context:
            started = f" that starts on line {exc.context_mark.line + 1}" if exc.context_mark else ""
            what += f" ({exc.context}{started})"
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        return None, [Problem(f"invalid YAML: {what}", file=name, line=line, col=col)]
    except yaml.YAMLError as exc:
        return None, [Problem(f"invalid YAML: {exc}", file=name, line=1, col=1)]
    problems: list[Problem] = []
    if node is not None:
        _duplicates(node, (), name, problems, set())
        if not isinstance(node, yaml.MappingNode):
            problems.append(
                Problem(
                    "the file must be a mapping of fields (key: value)",
                    file=name,
                    line=node.start_mark.line + 1,
                    col=node.start_mark.column + 1,
                )
            )
    return node, problems


def _duplicates(node: yaml.Node, at: Path_, name: str, problems: list[Problem], seen_nodes: set[int]) -> None:
    """Duplicate keys below ``node``. A node reached again through an alias was checked where its anchor is:
    ``seen_nodes`` keeps the walk linear in the file, not in the alias-expanded tree."""
    from dexspec.schema.errors import dotted

    if id(node) in seen_nodes:
        return
    seen_nodes.add(id(node))
    if isinstance(node, yaml.MappingNode):
        seen: dict[str, int] = {}
        for key, value in node.value:
            k = str(key.value)
            if k in seen:
                problems.append(
                    Problem(
                        f"duplicate key '{k}' (first set on line {seen[k]})",
                        path=dotted(at + (k,)),
                        file=name,
                        line=key.start_mark.line + 1,
                        col=key.start_mark.column + 1,
                    )
                )
            seen.setdefault(k, key.start_mark.line + 1)
            _duplicates(value, at + (k,), name, problems, seen_nodes)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _duplicates(item, at + (i,), name, problems, seen_nodes)


def _kind(node: yaml.Node) -> str:
    if isinstance(node, yaml.MappingNode):
        return "mapping"
    if isinstance(node, yaml.SequenceNode):
        return "sequence"
    return "scalar"


def node_sources(node: yaml.Node, file: str, prefix: Path_ = ()) -> list[tuple[Path_, Source]]:
    """Every path under ``node`` with its source, parents before children, skipping a top-level ``defaults``."""
    out: list[tuple[Path_, Source]] = []

    def walk(n: yaml.Node, at: Path_, key: yaml.Node | None) -> None:
        src = Source(
            _kind(n),
            file,
            n.start_mark.line + 1,
            n.start_mark.column + 1,
            key.start_mark.line + 1 if key is not None else None,
            key.start_mark.column + 1 if key is not None else None,
        )
        if at:
            out.append((at, src))
        if isinstance(n, yaml.MappingNode):
            for k, v in n.value:
                if not at and k.value == "defaults":
                    continue
                walk(v, at + (str(k.value),), k)
        elif isinstance(n, yaml.SequenceNode):
            for i, item in enumerate(n.value):
                walk(item, at + (i,), None)

    walk(node, prefix, None)
    return out


class SourceMap:
    """Dotted path -> `Source` of the composed spec, built by replaying the sources in merge order."""

    def __init__(self, fallback_file: str):
        self.sources: dict[Path_, Source] = {}
        self.fallback_file = fallback_file

    def apply(self, entries: Iterable[tuple[Path_, Source]]) -> None:
        """Merge one source over the earlier ones: a list or scalar replaces everything below its path."""
        for path, src in entries:
            if src.kind != "mapping" or (path in self.sources and self.sources[path].kind != "mapping"):
                n = len(path)
                for old in [p for p in self.sources if len(p) > n and p[:n] == path]:
                    del self.sources[old]
            self.sources[path] = src

    def set_override(self, path: Path_, override: str) -> None:
        self.apply([(path, Source("scalar", override=override))])

    def resolve(self, loc: Sequence[str | int]) -> tuple[Source | None, Path_, bool]:
        """The source of the deepest recorded path along ``loc``; also the path to show and whether ``loc`` was
        matched completely. ``low``/``high`` of a range written as ``[low, high]`` map to its items 0/1."""
        norm: list[str | int] = []
        for part in loc:
            parent = self.sources.get(tuple(norm))
            if part in ("low", "high") and parent is not None and parent.kind == "sequence":
                part = 0 if part == "low" else 1
            norm.append(part)
        matched = len(norm)
        while matched and tuple(norm[:matched]) not in self.sources:
            matched -= 1  # the deepest recorded prefix (an override may sit below a path no file set)
        cur: Path_ = tuple(norm[:matched])
        src = self.sources.get(cur)
        complete = matched == len(loc)
        # Below a scalar (an observation term written as a bare name, a range end) show the scalar's own path.
        shown = cur if (src is not None and src.kind == "scalar") else cur + tuple(loc[matched:])
        return src, shown, complete

    def problem(
        self, loc: Sequence[str | int], message: str, *, at_key: bool = False, severity: str = "error"
    ) -> Problem:
        """A `Problem` for ``loc`` placed at the value (or, with ``at_key`` or a missing value, at its key)."""
        from dexspec.schema.errors import dotted

        src, shown, complete = self.resolve(loc)
        if src is None:
            return Problem(message, path=dotted(shown), file=self.fallback_file, line=1, col=1, severity=severity)
        if src.override is not None:
            return Problem(message, path=dotted(shown), override=src.override, severity=severity)
        use_key = (at_key or not complete) and src.key_line is not None
        line, col = (src.key_line, src.key_col) if use_key else (src.line, src.col)
        return Problem(message, path=dotted(shown), file=src.file, line=line, col=col, severity=severity)
