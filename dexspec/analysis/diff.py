"""`dexspec diff A B`: what changed between two specs / runs / sweeps, and what it did to the results.

Both sides are validated into a Spec and dumped with ``model_dump`` before comparing, so Hydra defaults are
resolved, units are normalized (``180deg`` == ``3.14159rad``) and key order or comments cannot show up as changes.
A side may be a spec file, ``SPEC@GITREV`` (the spec and its config groups as committed at that revision), a run
folder or a sweep folder (several runs: seeds, or groups).
"""

from __future__ import annotations

import math
import subprocess
import tempfile
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field, replace
from pathlib import Path

from dexspec.analysis.revisions import commit_of, split_spec_rev
from dexspec.analysis.runs import SUMMARY_METRICS, Run, RunDataError, find_runs, flatten, folder_error, spec_dump
from dexspec.analysis.stats import compare, estimate
from dexspec.schema.loader import SpecError

#: Fields that describe rather than define an experiment; compared only with include_meta.
META_FIELDS = ("name", "description")
_REL_TOL = 1e-5  # 3.14159rad vs 180deg differ by 8e-7 relative: a rounding of the same value, not a change


class _Unset:
    def __repr__(self) -> str:
        return "unset"


UNSET = _Unset()


@dataclass
class Side:
    """One side of a diff: the specs of its runs (one spec for a spec file) and the runs themselves."""

    label: str
    specs: list[dict]
    runs: list[Run] = field(default_factory=list)


@dataclass
class Change:
    path: str
    old: object
    new: object

    def to_dict(self) -> dict:
        return {
            "path": self.path,
            "old": None if self.old is UNSET else self.old,
            "new": None if self.new is UNSET else self.new,
        }


# ---------------------------------------------------------------- resolving the arguments


def resolve(arg: str, where: tuple[str, ...] = ()) -> Side:
    """A spec file, SPEC@GITREV, a run folder or a sweep folder -> Side.

    ``where``: keep only the runs whose Hydra overrides include all of these (``reward=r1``), so one side can be a
    group of a bigger sweep, or the same group collected from several sweeps below a common folder.
    """
    from dexspec.launch.hydra_app import validate_jobs

    path = Path(arg)
    if where:
        if not path.is_dir():
            raise folder_error(arg, "--where selects runs of a run or sweep folder; this is not one")
        runs = [r for r in find_runs(path) if all(w in r.overrides for w in where)]
        if not runs:
            raise folder_error(arg, f"no runs below it with overrides {' '.join(where)}")
        return Side(label=f"{arg} [{' '.join(where)}]", specs=[r.spec for r in runs], runs=runs)
    if not path.exists() and "@" in arg:
        file_part, rev = split_spec_rev(arg)
        return Side(label=arg, specs=[spec_at_revision(Path(file_part), rev)])
    if path.is_file():
        (spec,) = validate_jobs(path, [[]], require_demos=False)
        return Side(label=arg, specs=[spec_dump(spec)])
    if path.is_dir():
        runs = find_runs(path)
        return Side(label=arg, specs=[r.spec for r in runs], runs=runs)
    raise folder_error(arg, "no such spec file, run folder or sweep folder (or SPEC@GITREV)", usage=True)


def _git(cwd: Path, *args: str) -> bytes:
    result = subprocess.run(["git", *args], cwd=cwd, capture_output=True)
    if result.returncode != 0:
        message = result.stderr.decode(errors="replace").strip().splitlines()
        raise folder_error(f"git {' '.join(args)}", message[-1] if message else "failed")
    return result.stdout


def spec_at_revision(path: Path, rev: str) -> dict:
    """The spec as committed at ``rev``: its whole folder (config groups, parent specs) materialized from git."""
    from dexspec.launch.hydra_app import validate_jobs

    path = path.resolve()
    if not path.parent.is_dir():
        raise folder_error(path.parent, f"no such folder (for {path.name}@{rev})")
    top = Path(_git(path.parent, "rev-parse", "--show-toplevel").decode().strip())
    commit = commit_of(top, path.name, rev)
    rel_dir = path.parent.relative_to(top).as_posix()
    listing = _git(top, "ls-tree", "-r", "--name-only", commit, "--", rel_dir if rel_dir != "." else ".")
    files = [line for line in listing.decode().splitlines() if line]
    rel_spec = (path.parent.relative_to(top) / path.name).as_posix()
    if rel_spec not in files:
        raise folder_error(f"{rel_spec}@{rev}", "the spec does not exist at that revision")
    with tempfile.TemporaryDirectory(prefix="dexspec-diff-") as tmp:
        for name in files:
            target = Path(tmp) / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(_git(top, "show", f"{commit}:{name}"))
        try:
            (spec,) = validate_jobs(Path(tmp) / rel_spec, [[]], require_demos=False)
        except SpecError as exc:  # point at the committed files, not the temp copy

            def at_rev(text: str | None) -> str | None:
                return (
                    None
                    if text is None
                    else text.replace(str(Path(tmp)) + "/", "").replace(rel_spec, f"{rel_spec}@{rev}")
                )

            raise RunDataError(
                [replace(p, file=at_rev(p.file), message=at_rev(p.message) or "") for p in exc.items]
            ) from None
        demos = spec.algorithm.dapg.demos
        if demos and demos.startswith(str(Path(tmp).resolve())):  # the same file's path in the working tree
            spec.algorithm.dapg.demos = str(top / Path(demos).relative_to(Path(tmp).resolve()))
    return spec_dump(spec)


# ---------------------------------------------------------------- spec diff


def same_value(a: object, b: object) -> bool:
    """Equal up to float rounding (units converted from different spellings), lists element-wise."""
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=_REL_TOL, abs_tol=1e-12)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same_value(x, y) for x, y in zip(a, b, strict=False))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_value(a[k], b[k]) for k in a)
    return a == b


def consensus(specs: list[dict]) -> tuple[dict[str, object], dict[str, list]]:
    """Fields equal in every spec of a side, and the fields that vary within it (with their distinct values)."""
    flats = [flatten(s) for s in specs]
    common: dict[str, object] = {}
    varies: dict[str, list] = {}
    for path in sorted(set().union(*flats)):
        values = [f.get(path, UNSET) for f in flats]
        if all(same_value(values[0], v) for v in values[1:]):
            common[path] = values[0]
        else:
            distinct: list = []
            for v in values:
                v = None if v is UNSET else v
                if not any(same_value(v, d) for d in distinct):
                    distinct.append(v)
            varies[path] = distinct
    return common, varies


def diff_flat(
    a: dict[str, object], b: dict[str, object], skip: AbstractSet[str] = frozenset(), include_meta: bool = False
) -> list[Change]:
    changes = []
    for path in sorted(set(a) | set(b)):
        if path in skip or (not include_meta and path in META_FIELDS):
            continue
        old, new = a.get(path, UNSET), b.get(path, UNSET)
        if old is UNSET and new is UNSET:
            continue
        if old is UNSET or new is UNSET or not same_value(old, new):
            changes.append(Change(path, old, new))
    return _collapse(changes, a, b)


def _absent_root(path: str, other: dict[str, object]) -> str:
    """The shortest prefix of ``path`` under which ``other`` has nothing (a whole added/removed subtree)."""
    parts = path.split(".")
    for i in range(1, len(parts) + 1):
        prefix = ".".join(parts[:i])
        if not any(p == prefix or p.startswith(prefix + ".") for p in other):
            return prefix
    return path


def _collapse(changes: list[Change], a: dict[str, object], b: dict[str, object]) -> list[Change]:
    """An added or removed reward term is one change holding its mapping, not one line per leaf."""
    out: list[Change] = []
    merged: dict[tuple[str, bool], Change] = {}
    for change in changes:
        if change.old is UNSET or change.new is UNSET:
            added = change.old is UNSET
            root = _absent_root(change.path, a if added else b)
            if root != change.path:
                key = (root, added)
                if key not in merged:
                    merged[key] = Change(root, UNSET if added else {}, {} if added else UNSET)
                    out.append(merged[key])
                node = merged[key].new if added else merged[key].old
                assert isinstance(node, dict), "the {} made above for this root"
                rest = change.path[len(root) + 1 :].split(".")
                for part in rest[:-1]:
                    node = node.setdefault(part, {})
                node[rest[-1]] = change.new if added else change.old
                continue
        out.append(change)
    return out


def diff_specs(a: dict, b: dict, include_meta: bool = False) -> list[Change]:
    """Dotted field paths whose value differs between two spec dumps."""
    return diff_flat(flatten(a), flatten(b), include_meta=include_meta)


# ---------------------------------------------------------------- results


def compare_results(a: list[Run], b: list[Run]) -> list[dict]:
    """Per metric: mean and 95% bootstrap CI over each side's runs, and B - A with its interval, a permutation
    test's p-value and a verdict (`dexspec.analysis.stats.compare`)."""
    names = list(SUMMARY_METRICS)
    for runs in (a, b):
        for run in runs:
            for term in run.reward_terms:
                if f"reward.{term}" not in names:
                    names.append(f"reward.{term}")
    values_a = [r.metric_values() for r in a]
    values_b = [r.metric_values() for r in b]
    rows = []
    for name in names:
        ea = estimate([v.get(name) for v in values_a])
        eb = estimate([v.get(name) for v in values_b])
        comparison = compare([v.get(name) for v in values_a], [v.get(name) for v in values_b])
        diff = None if ea.mean is None or eb.mean is None else eb.mean - ea.mean
        unit = SUMMARY_METRICS[name][1] if name in SUMMARY_METRICS else "mean episode sum"
        rows.append(
            {
                "metric": name,
                "unit": unit,
                "a": ea.to_dict(),
                "b": eb.to_dict(),
                "difference": diff,
                "comparison": comparison.to_dict(),
                "trained_a": _trained(a),
                "trained_b": _trained(b),
            }
        )
    return rows


def _trained(runs: list[Run]) -> str:
    return f"{sum(bool(r.summary.get('trained')) for r in runs)}/{len(runs)}"


def diff(
    arg_a: str, arg_b: str, include_meta: bool = False, where_a: tuple[str, ...] = (), where_b: tuple[str, ...] = ()
) -> dict:
    """The whole comparison as plain data (what --format json prints)."""
    side_a, side_b = resolve(arg_a, tuple(where_a)), resolve(arg_b, tuple(where_b))
    common_a, varies_a = consensus(side_a.specs)
    common_b, varies_b = consensus(side_b.specs)
    skip = set(varies_a) | set(varies_b)
    out = {
        "a": {"label": side_a.label, "runs": len(side_a.runs)},
        "b": {"label": side_b.label, "runs": len(side_b.runs)},
        "spec_changes": [c.to_dict() for c in diff_flat(common_a, common_b, skip, include_meta)],
        "varies_within": {"a": varies_a, "b": varies_b},
        "provenance_changes": provenance_changes(side_a.runs, side_b.runs),
        "results": compare_results(side_a.runs, side_b.runs) if side_a.runs and side_b.runs else [],
    }
    return out


def _provenance(runs: list[Run]) -> dict[str, object]:
    """What produced a side's runs, beyond the spec: the code version and each demo file's sha256."""
    out: dict[str, set] = {}
    for run in runs:
        code = run.summary.get("code_version") or {}
        commit = code.get("git_commit")
        version = f"{commit[:12]}{' (dirty)' if code.get('git_dirty') else ''}" if commit else None
        out.setdefault("code", set()).add(version or f"dexspec {run.summary.get('dexspec_version', '?')}")
        for path, sha in (run.summary.get("demo_files") or {}).items():
            out.setdefault(f"demo {path}", set()).add(sha[:12])
    return {k: sorted(v)[0] if len(v) == 1 else sorted(v) for k, v in out.items()}


def provenance_changes(a: list[Run], b: list[Run]) -> list[dict]:
    """A changed code version or demo file is a change of the experiment: listed like a spec change."""
    if not a or not b:
        return []
    pa, pb = _provenance(a), _provenance(b)
    return [
        {"path": key, "old": pa.get(key), "new": pb.get(key)}
        for key in sorted(set(pa) | set(pb))
        if pa.get(key) != pb.get(key)
    ]


def render(result: dict, fmt: str) -> str:
    """The diff as text, markdown or JSON (``dexspec diff --format``); see ``diff_format``."""
    from dexspec.analysis.diff_format import render as _render

    return _render(result, fmt)


__all__ = ["Change", "diff", "diff_specs", "render", "resolve", "spec_at_revision"]
