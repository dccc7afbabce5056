"""Resuming a sweep: `dexspec run --resume outputs/multirun/DATE/TIME` finishes what a killed or failed sweep left.

Hydra cannot resume a multirun (its job numbers restart and folders are overwritten), so `launch` records what a
sweep is in ``SWEEP/sweep.json`` before its first job starts: the spec file, the user's overrides, every job's
overrides and resolved spec, and the code version. A resume composes and validates the jobs again from the same
spec file and overrides, refuses (naming the difference) when a spec, an override or the code version no longer
matches the record, and then, job by job in order and in the job's own folder ``SWEEP/N``: skips a finished job,
resumes an interrupted one from its checkpoint, and runs a job that failed before its first checkpoint or never
started. Jobs run one after another in this process, so the resumed jobs end with the metrics an uninterrupted
sweep would have (same spec, same seed, same machine).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import yaml

from dexspec.core.safe_files import real_dir
from dexspec.launch.tasks import video_options
from dexspec.runtime.provenance import code_version
from dexspec.runtime.run_folder import atomic_write_text, refuse_links, writing
from dexspec.runtime.run_start import ALLOW_CODE_CHANGE
from dexspec.schema import Spec
from dexspec.schema.errors import Problem
from dexspec.schema.json_text import dumps as strict_json
from dexspec.schema.loader import SpecError

MANIFEST = "sweep.json"


def write_manifest(
    sweep_dir: Path,
    spec_path: Path,
    overrides: Sequence[str],
    jobs: Sequence[Sequence[str]],
    specs: Sequence[Spec],
    search: bool = False,
) -> None:
    """``SWEEP/sweep.json``: what a resume needs to finish the sweep and to refuse a different one. For an Optuna
    search (``search``) the jobs are its probe jobs (checked again on resume: the spec must resolve as it did)."""
    record = {
        "spec": str(spec_path),
        "overrides": list(overrides),
        "jobs": [
            {"overrides": list(job), "spec": spec.model_dump(mode="json")}
            for job, spec in zip(jobs, specs, strict=True)
        ],
        "code": code_version(),
    }
    if search:
        record["search"] = "optuna"
    with writing(sweep_dir):
        sweep_dir.mkdir(parents=True, exist_ok=True)
    refuse_links(sweep_dir)
    atomic_write_text(sweep_dir / MANIFEST, strict_json(record, indent=2) + "\n")  # never through a link


def is_sweep_folder(path: Path) -> bool:
    return (Path(path) / MANIFEST).is_file()


def _changed_fields(old: Any, new: Any, prefix: str = "") -> list[str]:
    if isinstance(old, dict) and isinstance(new, dict):
        out: list[str] = []
        for key in sorted(set(old) | set(new), key=str):
            out += _changed_fields(old.get(key), new.get(key), f"{prefix}.{key}" if prefix else str(key))
        return out
    return [] if old == new else [f"{prefix or '(spec)'}: {old!r} -> {new!r}"]


def _shape_problem(record: Any) -> str | None:
    """What is wrong with the shape of a sweep record (a crafted or damaged sweep.json), or None."""
    if not isinstance(record, dict):
        return f"expected a JSON object, found {type(record).__name__}"
    expected = {"spec": str, "overrides": list, "jobs": list, "code": dict}
    for key, kind in expected.items():
        if not isinstance(record.get(key), kind):
            return f"{key}: expected {kind.__name__}, found {type(record.get(key)).__name__}"
    if not all(isinstance(o, str) for o in record["overrides"]):
        return "overrides: expected a list of strings"
    for number, job in enumerate(record["jobs"]):
        if not isinstance(job, dict) or not isinstance(job.get("spec"), dict):
            return f"jobs[{number}]: expected an object with overrides and spec"
        if not isinstance(job.get("overrides"), list) or not all(isinstance(o, str) for o in job["overrides"]):
            return f"jobs[{number}].overrides: expected a list of strings"
    return None


def read_record(sweep_dir: Path) -> dict[str, Any]:
    """SWEEP/sweep.json, checked for the shape a resume relies on: one `SpecError` line naming the field, never a
    traceback (a sweep folder is shared like a run folder: untrusted)."""
    where = str(sweep_dir / MANIFEST)
    try:
        record = json.loads((sweep_dir / MANIFEST).read_text())
    except (OSError, ValueError) as exc:
        raise SpecError([Problem(f"not a readable sweep record ({exc})", file=where, line=0)]) from None
    problem = _shape_problem(record)
    if problem:
        raise SpecError([Problem(f"not a dexspec sweep record ({problem})", file=where, line=0)])
    return record


def check_resumable(
    sweep_dir: Path, overrides: Sequence[str], allow_code_change: bool = False
) -> tuple[dict[str, Any], list[Spec]]:
    """The sweep's record and its jobs' specs, validated again; `SpecError` naming what no longer matches. Other
    code is refused unless ``allow_code_change`` (``--allow-code-change``, the flag a single run's resume takes)."""
    from dexspec.launch.jobs import validate_jobs

    where = str(sweep_dir / MANIFEST)
    record = read_record(sweep_dir)
    jobs = [job["overrides"] for job in record["jobs"]]
    spec_path = Path(record["spec"])
    problems: list[Problem] = []
    if overrides and list(overrides) != record["overrides"]:
        added = [o for o in overrides if o not in record["overrides"]]
        missing = [o for o in record["overrides"] if o not in overrides]
        what = "; ".join([f"new override '{o}'" for o in added] + [f"override '{o}' left out" for o in missing])
        problems.append(Problem(f"this sweep was started with {record['overrides']}: {what}", file=where, line=0))
    code = code_version()
    recorded = record["code"]
    changed = (recorded.get("version"), recorded.get("git_commit")) != (code["version"], code["git_commit"])
    if changed and not allow_code_change:
        problems.append(
            Problem(
                f"the code changed since the sweep started: version {recorded.get('version')} commit "
                f"{recorded.get('git_commit')} -> version {code['version']} commit {code['git_commit']}; finish it "
                f"under this code on purpose with {ALLOW_CODE_CHANGE}",
                file=where,
                line=0,
            )
        )
    if problems:
        raise SpecError(problems)
    specs = validate_jobs(spec_path, jobs)
    for number, (job, spec) in enumerate(zip(record["jobs"], specs, strict=True)):
        changes = _changed_fields(job["spec"], spec.model_dump(mode="json"))
        if changes:
            problems.append(
                Problem(
                    f"job {number} ({' '.join(job['overrides']) or 'no overrides'}): {spec_path} now resolves "
                    f"differently: {'; '.join(changes[:5])}",
                    file=where,
                    line=0,
                )
            )
    if problems:
        raise SpecError(problems)
    return record, specs


def resume_sweep(
    sweep_dir: Path,
    overrides: Sequence[str],
    train: Callable[..., dict],
    make_task: Callable,
    quiet: bool = False,
    allow_code_change: bool = False,
) -> list[tuple[int, str]]:
    """Finish the sweep in ``sweep_dir``; returns (job number, what was done) for every job. With
    ``allow_code_change`` each resumed job records the code it was resumed under (its summary.json)."""
    record, specs = check_resumable(sweep_dir, overrides, allow_code_change)
    if record.get("search") == "optuna":  # the study in SWEEP/optuna.db says what is left (dexspec.launch.search)
        from dexspec.launch.hydra_app import launch

        spec_path, recorded = Path(record["spec"]), record["overrides"]
        folders = launch(spec_path, recorded, True, quiet, resume_dir=sweep_dir, allow_code_change=allow_code_change)
        return [(int(f.name), "trial run") for f in folders]
    more = {"allow_code_change": True} if allow_code_change else {}
    done: list[tuple[int, str]] = []
    for number, (job, spec) in enumerate(zip(record["jobs"], specs, strict=True)):
        folder = sweep_dir / str(number)
        summary = folder / "summary.json"
        if summary.is_file() and _finished(summary):
            done.append((number, "finished already"))
            continue
        refuse_links(folder)  # before anything is written there (train refuses it too, but after .hydra/)
        resume = (folder / "checkpoints" / "latest.pt").is_file()
        _write_job_overrides(folder, job["overrides"])
        train(spec, folder.resolve(), make_task, resume=resume, quiet=quiet, **more, **video_options(spec))
        done.append((number, "resumed from its checkpoint" if resume else "run"))
    return done


def _finished(summary: Path) -> bool:
    try:
        return bool(json.loads(summary.read_text()).get("finished"))
    except (OSError, ValueError, AttributeError):
        return False


def _write_job_overrides(folder: Path, overrides: list[str]) -> None:
    """A job Hydra never started gets the ``.hydra/overrides.yaml`` Hydra would have written (diff and report
    label and group a sweep's runs by it)."""
    path = folder / ".hydra" / "overrides.yaml"
    if not path.is_file():
        with writing(path.parent):
            real_dir(folder, parents=True)
            real_dir(path.parent)
        atomic_write_text(path, yaml.safe_dump(overrides))
