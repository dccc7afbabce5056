"""Read run folders (dexspec/runtime/RUN_FOLDER.md) and sweeps of them, and group runs for comparison.

A run folder is recognised by ``spec.yaml`` + ``summary.json``; a sweep (Hydra multirun folder) is any folder
holding run folders below it. Runs are grouped by what differs between them other than the seed: the Hydra
overrides of the job when ``.hydra/overrides.yaml`` exists (``reward=r1`` reads better than a list of reward
fields), otherwise the spec fields that differ.

Run folders are read as untrusted input: a file that is not UTF-8, not valid YAML/JSON/CSV or unreadable is one
error naming it; a metrics.csv that ends mid-row or has fewer rows than summary.json's iterations (a truncated
copy) is read up to its last complete row with a warning on stderr, never silently.
"""

from __future__ import annotations

import csv
import json
import math
import os
import sys
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from dexspec.schema import Spec
from dexspec.schema.errors import Problem
from dexspec.schema.loader import SpecError
from dexspec.schema.overrides import is_hydra_key, split_text
from dexspec.schema.run_spec import RunSpecError, read_run_spec

#: Metrics compared by `dexspec diff` and tabulated by `dexspec report`: name -> (summary key, unit).
SUMMARY_METRICS: dict[str, tuple[str, str]] = {
    "success_rate": ("final_eval_success", "fraction of eval rollouts"),
    "hold_rate": ("final_eval.hold", "fraction of eval rollouts"),
    "env_steps_to_trained": ("env_steps_to_trained", "steps"),
    "env_steps_to_paper_criterion": ("paper_criterion_at.env_steps", "steps"),
    "env_steps_to_hold": ("hold_at.env_steps", "steps"),
    "wall_s_to_trained": ("wall_s_to_trained", "s"),
    "robot_hours_to_trained": ("robot_hours_to_trained", "h"),
    "final_return": ("final_return", "return"),
}


class RunDataError(SpecError):
    """A folder that is not a run folder (or sweep of them) as analysis reads it: same error style as specs.

    (The runtime's ``RunFolderError`` is about writing one: a folder that already holds a run, a bad checkpoint.)
    """


def folder_error(where: object, message: str, usage: bool = False) -> RunDataError:
    """``WHERE: message`` in the spec error style (WHERE a path, or path:line:col); ``usage`` for a path that is
    not there at all (exit code 2)."""
    return RunDataError([Problem(message, file=str(where), line=0)], usage=usage)


@dataclass
class Run:
    path: Path
    spec: dict  # Spec.model_dump(mode="json"): defaults resolved, units normalized
    summary: dict
    metrics: dict[str, list[float]]  # metrics.csv column -> values (NaN where empty)
    overrides: list[str] = field(default_factory=list)  # .hydra/overrides.yaml (the job's overrides)

    @property
    def seed(self) -> int:
        return int(self.spec.get("seed", 0))

    @property
    def reward_terms(self) -> list[str]:
        return list(self.summary.get("reward_terms") or self.spec.get("reward", {}).keys())

    def final_term(self, key: str) -> float | None:
        """Last logged value of ``reward.<key>`` (mean episode sum of that weighted term)."""
        values = [v for v in self.metrics.get(f"reward.{key}", []) if not math.isnan(v)]
        return values[-1] if values else None

    def summary_value(self, key: str) -> object:
        """A summary.json value by dotted path (``paper_criterion_at.env_steps``); None where any part is absent."""
        value: object = self.summary
        for part in key.split("."):
            value = value.get(part) if isinstance(value, dict) else None
        return value

    def summary_number(self, key: str) -> float | None:
        """`summary_value` as a float (None where absent); a value that is not a number is a one-line error."""
        value = self.summary_value(key)
        if value is None or isinstance(value, (int, float)):
            return None if value is None else float(value)
        raise folder_error(self.path / "summary.json", f"{key} is {value!r}, expected a number")

    def metric_values(self) -> dict[str, float | None]:
        """The per-run numbers `diff` compares: summary metrics plus the final value of every reward term."""
        out: dict[str, float | None] = {}
        for name, (key, _) in SUMMARY_METRICS.items():
            out[name] = self.summary_number(key)
        for term in self.reward_terms:
            out[f"reward.{term}"] = self.final_term(term)
        return out


def spec_dump(spec: Spec) -> dict:
    """The normalized form compared by diff: every default filled in, units converted to SI."""
    return spec.model_dump(mode="json")


def warn(message: str) -> None:
    """A problem the reader can work around (a truncated metrics.csv): said on stderr, the command goes on."""
    print(f"warning: {message}", file=sys.stderr, flush=True)


def read_text(path: Path) -> str:
    """A run-folder file as text; not UTF-8 or unreadable is one error naming the file."""
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise folder_error(path, f"not UTF-8 text (byte {exc.start}: {exc.reason}); the file is damaged") from None
    except OSError as exc:
        raise folder_error(path, f"cannot read it ({exc.strerror or exc})") from None


def load_spec_file(path: Path) -> dict:
    """A run's spec.yaml as diff compares it (`spec_dump`), read by the one reader of a run's spec
    (`dexspec.schema.run_spec.read_run_spec`: an unversioned file is format 1 and migrated)."""
    try:
        return spec_dump(read_run_spec(path))
    except RunSpecError as error:
        raise folder_error(error.where, error.message) from None


def read_metrics(path: Path, iterations: int | None = None) -> dict[str, list[float]]:
    """metrics.csv as columns of floats (empty cells -> NaN, e.g. eval_success on iterations not evaluated).

    ``iterations``: how many rows summary.json promises; fewer complete rows is a warning (a truncated file).
    """
    if not path.is_file():
        return {}
    text = read_text(path)
    try:
        records = list(csv.reader(text.splitlines()))
    except csv.Error as exc:
        raise folder_error(path, f"not a CSV file ({exc})") from None
    header, body = (records[0], records[1:]) if records else ([], [])
    if body and (not text.endswith("\n") or len(body[-1]) != len(header)):
        warn(f"{path}: the last row ({len(body)}) is incomplete, the file was cut; using the {len(body) - 1} before it")
        body = body[:-1]
    complete = [r for r in body if len(r) == len(header)]
    if len(complete) != len(body):
        warn(f"{path}: {len(body) - len(complete)} rows do not have the {len(header)} columns of the header; skipped")
    if iterations is not None and len(complete) < iterations:
        warn(
            f"{path}: {len(complete)} rows, but summary.json says {iterations} iterations; the file is truncated, its "
            f"curves end at iteration {len(complete)}"
        )
    columns: dict[str, list[float]] = {name: [] for name in header}
    for row in complete:
        for name, cell in zip(header, row, strict=True):
            cell = cell.strip()
            try:
                columns[name].append(float(cell) if cell else math.nan)
            except ValueError:
                columns[name].append(math.nan)
    return columns


def is_run_folder(path: Path) -> bool:
    return (path / "spec.yaml").is_file() and (path / "summary.json").is_file()


#: The types of the summary.json fields analysis reads (RUN_FOLDER.md); None (JSON null) or absent is always allowed.
NUMBER = (int, float)
SUMMARY_TYPES: dict[str, tuple[type, ...]] = {
    **dict.fromkeys(
        (
            "final_eval_success",
            "random_return",
            "final_return",
            "best_return",
            "env_steps_to_trained",
            "wall_s_to_trained",
            "robot_hours_to_trained",
            "iteration_trained",
            "env_steps",
            "wall_s",
            "robot_hours",
        ),
        NUMBER,
    ),
    "iterations": (int,),
    **dict.fromkeys(("paper_criterion_at", "hold_at", "final_eval", "chance", "code_version", "demo_files"), (dict,)),
    **dict.fromkeys(("reward_terms", "confirmations", "resumed_code_versions"), (list,)),
    **dict.fromkeys(("trained", "finished"), (bool,)),
    **dict.fromkeys(("dexspec_version", "spec_sha256", "spec_name", "algorithm"), (str,)),
}
_NAMES = {
    int: "an integer",
    float: "a number",
    dict: "a mapping",
    list: "a list",
    bool: "true or false",
    str: "a string",
}


def _wrong(value: object, kinds: tuple[type, ...]) -> bool:
    if value is None:
        return False
    if isinstance(value, bool) and bool not in kinds:  # JSON true is not a number of steps
        return True
    return not isinstance(value, kinds)


def summary_problem(summary: dict) -> str | None:
    """The first summary.json field whose type analysis cannot use, as ``field: expected ..., found ...``."""
    for key, kinds in SUMMARY_TYPES.items():
        value = summary.get(key)
        if _wrong(value, kinds):
            what = "a number" if kinds == NUMBER else _NAMES[kinds[0]]
            return f"{key}: expected {what}, found {json.dumps(value)[:60]}"
    checks = [
        ("reward_terms", summary.get("reward_terms") or [], lambda v: isinstance(v, str), "names (strings)"),
        ("demo_files", (summary.get("demo_files") or {}).values(), lambda v: isinstance(v, str), "sha256 strings"),
        (
            "code_version",
            (summary.get("code_version") or {}).values(),
            lambda v: v is None or isinstance(v, (str, bool)),
            "version, git_commit and git_dirty as strings or true/false",
        ),
    ]
    for key, values, ok, what in checks:
        if not all(ok(v) for v in values):
            return f"{key}: expected {what}"
    return None


def read_run(path: Path) -> Run:
    path = Path(path)
    if not is_run_folder(path):
        raise folder_error(path, "not a run folder (expected spec.yaml and summary.json in it)")
    try:
        summary = json.loads(read_text(path / "summary.json"))
    except json.JSONDecodeError as exc:
        where = f"{path / 'summary.json'}:{exc.lineno}:{exc.colno}"
        raise folder_error(where, f"not valid JSON ({exc.msg}); the file is damaged or cut") from None
    if not isinstance(summary, dict):
        raise folder_error(path / "summary.json", "expected a JSON object (the run's summary)")
    problem = summary_problem(summary)
    if problem:  # a crafted or damaged summary: one line here, not a traceback in report or diff
        raise folder_error(path / "summary.json", problem)
    overrides_file = path / ".hydra" / "overrides.yaml"
    try:
        overrides = yaml.safe_load(read_text(overrides_file)) if overrides_file.is_file() else []
    except yaml.YAMLError as exc:
        raise folder_error(overrides_file, f"not valid YAML ({' '.join(str(exc).split())})") from None
    if not isinstance(overrides, list | type(None)):
        raise folder_error(overrides_file, "expected a list of overrides")
    iterations = summary.get("iterations")
    return Run(
        path=path,
        spec=load_spec_file(path / "spec.yaml"),
        summary=summary,
        metrics=read_metrics(path / "metrics.csv", iterations if isinstance(iterations, int) else None),
        overrides=[str(o) for o in overrides or []],
    )


def _job_order(path: Path) -> tuple:
    """Sort sweep jobs numerically (Hydra names them 0, 1, ..., 10), other folders by name."""
    return tuple((0, int(p), "") if p.isdigit() else (1, 0, p) for p in path.parts)


def _run_folders_below(root: Path) -> set[Path]:
    """Run folders under ``root``, following symlinks (a folder of links can assemble one group from several
    sweeps) but visiting each real folder once, so a link loop cannot recurse forever."""
    found: set[Path] = set()
    seen: set[str] = set()
    for folder, subdirs, _files in os.walk(root, followlinks=True):
        real = os.path.realpath(folder)
        if real in seen:
            subdirs[:] = []
            continue
        seen.add(real)
        if is_run_folder(Path(folder)):
            found.add(Path(folder))
            subdirs[:] = [d for d in subdirs if d not in ("checkpoints", ".hydra")]
    return found


def find_runs(path: Path) -> list[Run]:
    """The run folder itself, or every run folder below a sweep folder, in job order."""
    path = Path(path)
    if is_run_folder(path):
        return [read_run(path)]
    if not path.is_dir():
        raise folder_error(path, "no such run folder or sweep folder")
    found = sorted(_run_folders_below(path), key=_job_order)
    if not found:
        raise folder_error(path, "no run folders below it (a run folder holds spec.yaml and summary.json)")
    return [read_run(p) for p in found]


def _is_seed_override(override: str) -> bool:
    """Lexically (`split_text`): the overrides come from a run folder's record, which need not parse."""
    return split_text(override)[1] == "seed"


def _is_hydra_override(override: str) -> bool:
    return is_hydra_key(split_text(override)[1])


def flatten(data: object, prefix: str = "") -> dict[str, object]:
    """Dotted paths -> leaf values. Lists and {low, high} ranges are leaves; None and empty mappings are dropped,
    so an unset optional field and a missing one compare equal."""
    if isinstance(data, dict) and data and set(data) != {"low", "high"}:
        out: dict[str, object] = {}
        for key, value in data.items():
            out.update(flatten(value, f"{prefix}.{key}" if prefix else str(key)))
        return out
    if data is None or data == {}:
        return {}
    if isinstance(data, dict):  # a Range
        return {prefix: [data["low"], data["high"]]}
    if isinstance(data, list):
        return {prefix: [v["name"] if isinstance(v, dict) and set(v) == {"name"} else v for v in data]}
    return {prefix: data}


def group_label(run: Run, varying: list[str], shared: AbstractSet[str] = frozenset()) -> str:
    """What distinguishes this run's group: its non-seed overrides not shared by every run, else the varying
    non-seed spec fields."""
    if run.overrides:
        parts = [o for o in run.overrides if not _is_seed_override(o) and not _is_hydra_override(o) and o not in shared]
        return " ".join(parts) if parts else "defaults"
    flat = flatten(run.spec)
    parts = [f"{p}={flat.get(p)}" for p in varying if p != "seed"]
    if len(parts) > 3:
        parts = parts[:3] + [f"(+{len(parts) - 3} more)"]
    return " ".join(parts) if parts else run.spec.get("name", "run")


def varying_fields(runs: list[Run]) -> list[str]:
    """Dotted spec paths whose value is not the same in every run."""
    flats = [flatten(r.spec) for r in runs]
    paths = sorted(set().union(*flats)) if flats else []
    return [p for p in paths if len({json.dumps(f.get(p), sort_keys=True) for f in flats}) > 1]


def spec_identity(run: Run) -> str:
    """What makes two runs seeds of one experiment: the whole resolved spec but its seed. Overrides alone are not
    enough: a valve sweep and a box sweep both run with ``reward=r1``."""
    return json.dumps({k: v for k, v in run.spec.items() if k != "seed"}, sort_keys=True, default=str)


def group_runs(runs: list[Run]) -> dict[str, list[Run]]:
    """Runs grouped by their resolved spec minus the seed (`spec_identity`), labelled by their overrides (else the
    spec fields that vary); groups in order of first appearance. Groups whose labels coincide (same overrides,
    different specs) get the spec fields that tell them apart added to their labels."""
    varying = varying_fields(runs)
    with_overrides = [set(r.overrides) for r in runs if r.overrides]
    shared = set.intersection(*with_overrides) if len(with_overrides) == len(runs) and len(runs) > 1 else set()
    by_spec: dict[str, list[Run]] = {}
    for run in runs:
        by_spec.setdefault(spec_identity(run), []).append(run)
    by_label: dict[str, list[list[Run]]] = {}
    for members in by_spec.values():
        by_label.setdefault(group_label(members[0], varying, shared), []).append(members)
    groups: dict[str, list[Run]] = {}
    for label, sets in by_label.items():
        if len(sets) == 1:
            groups[label] = sets[0]
            continue
        apart = [p for p in varying_fields([members[0] for members in sets]) if p not in ("seed", "description")]
        apart.sort(key=lambda p: p != "name")  # the spec's name first: it reads best
        for members in sets:
            flat = flatten(members[0].spec)
            parts = [f"{p}={flat.get(p)}" for p in apart[:3]] + (
                [f"(+{len(apart) - 3} more)"] if len(apart) > 3 else []
            )
            groups[f"{label} [{' '.join(parts)}]"] = members
    return groups
