"""One front door from a spec file and its overrides to the jobs a command runs: `load_jobs`.

A job is one composition of the spec (Hydra's defaults list + that job's overrides), validated once (pydantic, the
semantic checks, an ``emulator://`` port's own parser). `dexspec run` (every job of a ``-m`` sweep, an Optuna
search's probe jobs), `dexspec show`, the commands that take ``SPEC [KEY=VALUE...]`` (eval, compile, render), the
sweep resume and the Optuna trials all come through here, so dexspec composes a spec once per job
(`tests/launch/test_front_door.py` counts it; Hydra's own compositions for its run folders are listed in
`dexspec.launch.hydra_app`). The `Job` carries the validated `Spec` the run trains and what the composition saw
before the overrides (``base``: `compose.hydra_form`'s choice of ``++`` for Hydra, without composing the spec
again). Overrides are read through `dexspec.schema.overrides` (one parser, one error line).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from dexspec.schema import Spec
from dexspec.schema.errors import Problem
from dexspec.schema.loader import SpecError, check_spec
from dexspec.schema.overrides import parse_override, parse_overrides, quote_urls, spec_overrides


@dataclass(frozen=True)
class Job:
    """One job: its spec overrides (as Hydra is handed them), the validated spec, and the composition before the
    overrides (None where it could not be captured)."""

    overrides: tuple[str, ...]
    spec: Spec
    base: dict | None = field(default=None, compare=False, repr=False)

    @property
    def key(self) -> tuple[str, ...]:
        return job_key(self.overrides)


def load_jobs(
    spec_path: str | Path,
    overrides: Sequence[str] = (),
    multirun: bool = False,
    *,
    require_demos: bool = True,
    check_port: bool = True,
) -> list[Job]:
    """Every job of ``spec_path`` + ``overrides`` (the cartesian product of the sweeps with ``-m``), each composed
    and validated once; one `SpecError` holding the problems of all jobs otherwise (`expand_jobs`, `check_jobs`).

    ``check_port=False``: a hardware spec's ``emulator://`` URL is left to the command that opens it (`show`
    prints the spec as `validate` without ``--hardware`` checks it; `demos record` names it as it stops)."""
    jobs = expand_jobs(quote_urls(round_ranges(overrides)), multirun)
    return check_jobs(Path(spec_path), jobs, require_demos, check_port=check_port)


def expand_jobs(overrides: Sequence[str], multirun: bool) -> list[list[str]]:
    """The spec overrides of each job Hydra will launch (Hydra's own overrides left out).

    For ``-m`` this is the cartesian product of the comma-separated sweeps, as Hydra's basic sweeper expands it.
    Without ``-m`` a sweep value is an error, as it is for Hydra.
    """
    ours = spec_overrides(overrides)
    sweeps = [o for o in ours if o.kind == "sweep"]
    if not multirun:
        if sweeps:
            raise SpecError([Problem("a sweep (a,b,...) needs -m/--multirun", override=o.text) for o in sweeps])
        return [[o.text for o in ours]]
    bad = [o for o in sweeps if not o.parsed.is_discrete_sweep()]
    if bad:
        raise SpecError(
            [
                Problem(
                    "only comma-separated sweeps (a,b,c) are supported by the basic sweeper; an interval() is "
                    "searched with hydra/sweeper=optuna",
                    override=o.text,
                )
                for o in bad
            ]
        )
    # Hydra's basic sweeper expands the same way, through the same public Override methods, so each job's strings
    # match the overrides Hydra hands the task function (job_key).
    choices = [
        [f"{o.parsed.get_key_element()}={v}" for v in o.parsed.sweep_string_iterator()]
        if o.kind == "sweep"
        else [f"{o.parsed.get_key_element()}={o.parsed.get_value_element_as_str()}"]
        for o in ours
    ]
    return [list(job) for job in itertools.product(*choices)]


def round_ranges(overrides: Sequence[str]) -> list[str]:
    """Each ``range()`` sweep as the comma list of its values, floats spelt short (`units.short_number`): Hydra's
    own expansion steps by repeated addition, so ``range(0.05,0.2,0.05)`` gave a job ``0.15000000000000002`` in its
    spec, its ``.hydra/overrides.yaml`` (the labels of `dexspec report` and `diff`) and any folder named after its
    overrides. Anything else (and anything that does not parse: its error comes later) is left as given."""
    from hydra.core.override_parser.types import RangeSweep

    from dexspec.schema.units import short_number

    out = []
    for text in overrides:
        try:
            override = parse_override(text).parsed
        except SpecError:  # named, in the front door's words, when the jobs are expanded
            out.append(text)
            continue
        value = override.value()
        if isinstance(value, RangeSweep) and not value.shuffle and not value.tags:
            values = ",".join(short_number(v) if isinstance(v, float) else str(v) for v in override.sweep_iterator())
            out.append(f"{override.get_key_element()}={values}")
        else:
            out.append(text)
    return out


def validate_jobs(spec_path: Path, jobs: Sequence[Sequence[str]], require_demos: bool = True) -> list[Spec]:
    """The validated spec of every job (`check_jobs` without the rest of each `Job`).

    ``require_demos=False`` for reading specs back (diff, report): a moved demo file must not hide a run.
    """
    return [job.spec for job in check_jobs(Path(spec_path), jobs, require_demos)]


def check_jobs(
    spec_path: Path, jobs: Sequence[Sequence[str]], require_demos: bool = True, *, check_port: bool = True
) -> list[Job]:
    """Compose and validate every job once; raise one SpecError holding the errors of all jobs (each job named when
    several)."""
    out: list[Job] = []
    found: dict[str, tuple[Problem, list[int]]] = {}  # one line per problem, listing the sweep jobs it affects
    usage = False  # a spec that cannot be read at all (no such file): the CLI's exit code 2
    for number, job in enumerate(jobs):
        try:
            result = check_spec(spec_path, job, require_demos=require_demos)
            if result.errors or result.spec is None:
                raise SpecError(
                    result.errors or result.problems, usage=any(p.severity == "usage" for p in result.problems)
                )
            if check_port:
                _check_hardware_port(result.spec)
            out.append(Job(tuple(job), result.spec, result.base))
        except SpecError as exc:
            usage |= exc.usage
            for problem in exc.items:
                found.setdefault(str(problem), (problem, []))[1].append(number)
        except Exception as exc:  # anything else the loader lets through: still name the job, never a traceback
            problem = Problem(describe_error(exc), file=str(spec_path), line=0)
            found.setdefault(str(problem), (problem, []))[1].append(number)
    if found:
        errors = []
        for problem, numbers in found.values():
            if len(jobs) > 1 and len(numbers) == len(jobs):
                problem = replace(problem, message=f"{problem.message} [all {len(jobs)} sweep jobs]")
            elif len(jobs) > 1:
                which = "; ".join(f"{n}: {' '.join(jobs[n]) or 'no overrides'}" for n in numbers)
                problem = replace(problem, message=f"{problem.message} [sweep job {which}]")
            errors.append(problem)
        raise SpecError(errors, usage=usage)
    return out


def _check_hardware_port(spec: Spec) -> None:
    """An ``emulator://`` port URL is checked by the hardware backend's own parser before any run folder exists,
    so `dexspec run` refuses what `dexspec validate --hardware` refuses, with the same message."""
    if spec.backend == "hardware":
        from dexspec.hardware.ports import check_port

        check_port(spec)  # EmulatorURLError: reported by check_jobs as a problem of the spec file


def describe_error(exc: Exception) -> str:
    """One readable line for an exception that is not a SpecError (Hydra composition, pydantic)."""
    from pydantic import ValidationError

    if isinstance(exc, ValidationError):
        return "; ".join(f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in exc.errors())
    return " ".join(str(exc).split())


def job_key(overrides: Sequence[str]) -> tuple[str, ...]:
    """How a job is recognized, by us before launching and by Hydra's task function: its spec overrides, spelt
    without the ``+``/``++`` and value quotes that ``compose.hydra_form`` may have added for Hydra (Hydra's own
    settings left out)."""
    return tuple(sorted(o.plain for o in parse_overrides(overrides) if o.kind != "hydra"))


def common_base(jobs: Sequence[Job]) -> dict | None:
    """What every job's composition held before its overrides (keys present in all of them), for
    `compose.hydra_form`: a key absent from any job is handed to Hydra with ``++`` (set or add), which is right for
    every job. None when a base could not be captured."""
    bases = [job.base for job in jobs if job.base is not None]
    if not bases or len(bases) != len(jobs):
        return None
    out = bases[0]
    for other in bases[1:]:
        out = _intersect(out, other)
    return out


def _intersect(a: dict, b: dict) -> dict:
    """The keys of ``a`` also in ``b``, recursively through mappings both hold (values: ``a``'s)."""
    return {
        k: _intersect(v, b[k]) if isinstance(v, dict) and isinstance(b[k], dict) else v for k, v in a.items() if k in b
    }
