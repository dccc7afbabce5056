"""Checks that need the whole spec: consistency between sections, the catalogue, the bus and the demo file.

Each check yields an `Issue` with the field path it concerns; the loader turns the path into the file position
that set it, so these read like any other spec error. Nothing here imports a simulator or torch.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from dexspec.schema import catalog
from dexspec.schema.asset_needs import unprovided as _unprovided
from dexspec.schema.models import Spec
from dexspec.schema.provenance import display_name
from dexspec.schema.robot_description import RobotDescription, RobotDescriptionError, describe
from dexspec.schema.sizes import action_size, observation_size, observed_terms

Loc = tuple[str | int, ...]


@dataclass(frozen=True)
class Issue:
    loc: Loc
    message: str
    at_key: bool = False  # point at the key (e.g. a section that is wrong as a whole) rather than its value
    severity: str = "error"


def check(spec: Spec, spec_dir: Path, *, require_demos: bool = True) -> list[Issue]:
    """Every semantic problem of ``spec``; demo paths are relative to ``spec_dir``."""
    issues: list[Issue] = []
    from dexspec.schema import robot_file  # it imports Issue from here

    robot_issues = list(robot_file.check(spec, spec_dir))
    issues.extend(robot_issues)
    for rule in (_observations, _terms, _success, _algorithm, _plant, _memory, _engine):
        issues.extend(rule(spec))
    if not robot_issues:
        issues.extend(_joint_limits(spec, spec_dir))
        issues.extend(_hardware(spec, spec_dir))
    from dexspec.schema import trainable  # valid field by field, yet can never train (a module of its own)

    issues.extend(trainable.check(spec))
    issues.extend(_demos(spec, spec_dir, require_demos))
    from dexspec.schema import object_file  # it imports Issue from here

    issues.extend(object_file.check(spec, spec_dir))
    return issues


def _names(items: object) -> str:
    return ", ".join(str(i) for i in items)  # type: ignore[union-attr]


def _observations(spec: Spec) -> Iterator[Issue]:
    seen: set[str] = set()
    for i, name in enumerate(spec.observation.names):
        if name in seen:
            yield Issue(("observation", "terms", i), f"observation term '{name}' is listed twice")
        seen.add(name)
        problem = _unprovided(f"observation term '{name}'", catalog.OBSERVATION_TERMS[name], spec)
        if problem:
            yield Issue(("observation", "terms", i), problem)


def _needs(what: str, name: str, info: catalog.TermInfo, spec: Spec) -> str | None:
    observed = observed_terms(spec)
    if info.needs_any and not any(n in observed for n in info.needs_any):
        return (
            f"{what} '{name}' needs the observation {' or '.join(info.needs_any)}, which the spec does not "
            f"observe (observation.terms: {_names(observed)}); add one to observation.terms"
        )
    return _unprovided(f"{what} '{name}'", info, spec)


def _terms(spec: Spec) -> Iterator[Issue]:
    for key, term in spec.reward.items():
        problem = _needs("reward term", term.term, catalog.REWARD_TERMS[term.term], spec)
        if problem:
            yield Issue(("reward", key, "term"), problem)
    for line in catalog.PLUGINS.problems:  # an installed plugin refused (a clash, no facts file): say so, once
        yield Issue(("reward",), line, at_key=True, severity="warning")
    for line in catalog.ASSET_PLUGINS.problems:  # an installed object plugin refused: likewise
        yield Issue(("object",), line, at_key=True, severity="warning")


def _success(spec: Spec) -> Iterator[Issue]:
    s = spec.success
    problem = _needs("success signal", s.signal, catalog.SUCCESS_SIGNALS[s.signal], spec)
    if problem:
        yield Issue(("success", "signal"), problem)
    if s.threshold <= 0:
        yield Issue(
            ("success", "threshold"),
            f"must be > 0, got {s.threshold:g} rad: "
            + (
                "|d_theta| is never below it"
                if s.criterion == "fraction_below"
                else "every episode would count as a success"
            ),
        )
    if s.criterion == "fraction_below":
        if s.signal == "object_angle_error" and s.threshold >= 3.141592653589793:
            yield Issue(
                ("success", "threshold"),
                f"{s.threshold:g} rad is at least 180deg: |d_theta| is always "
                "below it, so every episode would count as a success; expected e.g. 20deg",
            )
        if s.min_fraction <= 0:
            yield Issue(
                ("success", "min_fraction"),
                "must be > 0 for criterion fraction_below (0 makes every episode a success); the paper uses 0.2",
            )
    pairs = {
        ("any_above", "object_angle_error"): "far from the goal",
        ("fraction_below", "object_opening"): "the object has barely moved",
    }
    if (s.criterion, s.signal) in pairs:
        yield Issue(
            ("success", "criterion"),
            f"{s.criterion} on {s.signal} counts an episode as a success when "
            f"{pairs[s.criterion, s.signal]}; expected fraction_below with object_angle_error (valve, box) "
            "or any_above with object_opening (door)",
            severity="warning",
        )
    if s.criterion == "any_above" and "min_fraction" in s.model_fields_set:
        yield Issue(
            ("success", "min_fraction"),
            "is only used by criterion fraction_below; remove it or set success.criterion: fraction_below",
            severity="warning",
        )


def _algorithm(spec: Spec) -> Iterator[Issue]:
    algo = spec.algorithm
    if algo.name in ("dapg", "bc") and not algo.dapg.demos:
        yield Issue(
            ("algorithm", "name"),
            f"algorithm '{algo.name}' learns from demonstrations but "
            "algorithm.dapg.demos is not set; expected the path of an MCAP demo file "
            "(e.g. demos/valve_20.mcap, made with `dexspec demos generate`)",
        )
    if spec.evaluation.rollouts < 1:  # also a Field constraint; kept for specs built in code with model_construct
        yield Issue(("evaluation", "rollouts"), "must be >= 1: success is measured on evaluation rollouts")


def _plant(spec: Spec) -> Iterator[Issue]:
    """Plant effects that would silently do nothing: a delay no action outlives, a deadband without a PD servo."""
    r, horizon = spec.randomization, spec.algorithm.horizon
    if r.action_latency >= horizon:
        yield Issue(
            ("randomization", "action_latency"),
            f"{r.action_latency} control steps is not shorter than algorithm.horizon ({horizon}): no action would "
            f"reach the plant; expected at most {horizon - 1}",
        )
    if r.deadband > 0 and spec.action.mode in ("torque", "torque_rate"):
        yield Issue(
            ("randomization", "deadband"),
            f"a servo deadband needs a PD action mode (position, velocity, acceleration), not action.mode "
            f"{spec.action.mode}; expected 0",
        )


def _memory(spec: Spec) -> Iterator[Issue]:
    """Refuse a run that cannot fit in this machine's memory (see resources.py for what the estimate counts)."""
    from dexspec.schema.resources import available_memory, estimate_memory, format_bytes

    need = estimate_memory(spec)
    have = available_memory()
    if need.total <= have:
        return
    alg = spec.algorithm
    # Point at the knob furthest from the shipped specs' size (150 x 40 steps, two 64-unit layers per net).
    batch_factor = alg.trajectories_per_iter * alg.horizon / 6000
    width_factor = max(sum(alg.policy.hidden_sizes), sum(alg.value.hidden_sizes)) / 128
    if width_factor > batch_factor:
        policy_wider = sum(alg.policy.hidden_sizes) >= sum(alg.value.hidden_sizes)
        loc: Loc = ("algorithm", "policy" if policy_wider else "value", "hidden_sizes")
        advice = f"use smaller {'.'.join(str(p) for p in loc)}"
    else:
        loc = ("algorithm", "trajectories_per_iter" if alg.trajectories_per_iter >= alg.horizon else "horizon")
        advice = "lower algorithm.trajectories_per_iter or algorithm.horizon"
    yield Issue(
        loc,
        f"a run needs about {format_bytes(need.total)} of memory (rollouts {format_bytes(need.rollouts)}: "
        f"{alg.trajectories_per_iter} trajectories x {alg.horizon} steps; networks {format_bytes(need.networks)}: "
        f"{need.parameters} weights and their activations; simulator {format_bytes(need.simulator)}) but this "
        f"machine has {format_bytes(have)} available; {advice}",
    )


def _joint_limits(spec: Spec, spec_dir: Path) -> Iterator[Issue]:
    """The joint-limit merge rule's refusals (``robot_description``: the one place it is written)."""
    description = _description(spec, spec_dir)
    if description is None:
        return
    for name, message, at_key in description.limit_problems(spec.robot.joint_limits):
        yield Issue(("robot", "joint_limits", name), message, at_key=at_key)


def _description(spec: Spec, spec_dir: Path) -> RobotDescription | None:
    """The robot's description; None where an MJCF robot's file is unusable (``robot_file.check`` and the
    compiled-file check report that, with the names the file does have)."""
    try:
        return describe(spec, spec_dir)
    except RobotDescriptionError:
        return None


def _deg(radians: float) -> str:
    return f"{math.degrees(radians):.3g}deg"


def _hardware(spec: Spec, spec_dir: Path) -> Iterator[Issue]:
    if spec.backend != "hardware":
        return
    robot = _description(spec, spec_dir)
    if robot is None:
        return
    available = [*(r for r, info in catalog.ROBOTS.items() if info.hardware_available), "mjcf"]
    if not robot.hardware_available:
        yield Issue(
            ("robot", "type"), f"the hardware backend for {robot.name} is not available yet (only {_names(available)})"
        )
    hw = spec.hardware
    if hw is None:
        yield Issue(("backend",), "backend 'hardware' needs a 'hardware' section (port, baud, motor_ids, ...)")
        return
    if hw.baud not in catalog.DYNAMIXEL_BAUDS:
        yield Issue(
            ("hardware", "baud"),
            f"{hw.baud} is not a Dynamixel baud rate; expected one of: {_names(catalog.DYNAMIXEL_BAUDS)}",
        )
    n = len(robot.joints)
    if len(hw.motor_ids) != n:
        yield Issue(
            ("hardware", "motor_ids"),
            f"{len(hw.motor_ids)} motor ids for the {n} joints of {robot.name}; expected one id per joint",
        )
    dupes = sorted({i for i in hw.motor_ids if hw.motor_ids.count(i) > 1})
    if dupes:
        yield Issue(("hardware", "motor_ids"), f"motor ids must be unique, repeated: {_names(dupes)}")
    if hw.object_motor_id in hw.motor_ids:
        yield Issue(("hardware", "object_motor_id"), f"id {hw.object_motor_id} is also a finger motor id")
    if robot.servo is not None and hw.safety.max_velocity > robot.servo.max_velocity + 1e-9:
        yield Issue(
            ("hardware", "safety", "max_velocity"),
            f"{hw.safety.max_velocity:g} rad/s is looser than the {robot.name} profile's joint speed limit "
            f"{robot.servo.max_velocity:.4g} rad/s, which the simulation trains under; expected at most that",
        )
    for part in ("scale", "offset"):
        values = getattr(hw.calibration, part)
        if values is not None and len(values) != n:
            yield Issue(
                ("hardware", "calibration", part),
                f"{len(values)} values for the {n} joints of {robot.name}; expected one per joint",
            )
    if hw.baud in catalog.DYNAMIXEL_BAUDS:
        limit = catalog.max_bus_rate_hz(hw.baud, len(hw.motor_ids) + 1)
        if spec.robot.control_rate > limit:
            yield Issue(
                ("robot", "control_rate"),
                f"{spec.robot.control_rate:g} Hz is faster than the Dynamixel "
                f"bus can serve at {hw.baud} baud with {len(hw.motor_ids) + 1} motors (at most "
                f"{limit:.0f} Hz); lower robot.control_rate or raise hardware.baud",
            )


def warp_installed() -> bool:
    """Whether MuJoCo Warp can be imported (looked up, not imported: validate stays fast)."""
    return importlib.util.find_spec("mujoco_warp") is not None


# What a spec can ask for that MuJoCo Warp 4.0 cannot simulate: found by putting every shipped spec's compiled
# model on it and stepping it (tests/compile/test_warp_task.py keeps each entry honest).
FOAM_ON_WARP = (
    "'foam' cannot run on sim.engine 'warp': MuJoCo Warp's Newton solver cannot step the foam's interpolated flex "
    "spokes under the discrete integrator they need; use sim.engine=mujoco"
)


def _engine(spec: Spec) -> Iterator[Issue]:
    sim = spec.sim
    if sim.device == "cuda" and sim.engine != "warp":
        yield Issue(("sim", "device"), "'cuda' needs sim.engine: warp (MuJoCo's C engine runs on the CPU only)")
    if sim.engine != "warp":
        return
    if spec.backend == "hardware":
        yield Issue(("sim", "engine"), "'warp' simulates backend 'sim' only; this spec drives hardware")
        return
    if not warp_installed():
        yield Issue(("sim", "engine"), "'warp' needs MuJoCo Warp, which is not installed: pip install 'dexspec[warp]'")
    if getattr(spec.object, "material", None) == "foam":
        yield Issue(("object", "material"), FOAM_ON_WARP)


def _demos(spec: Spec, spec_dir: Path, require: bool) -> Iterator[Issue]:
    demos = spec.algorithm.dapg.demos
    if not demos or spec.algorithm.name not in ("dapg", "bc"):
        return
    loc = ("algorithm", "dapg", "demos")
    file = Path(demos) if Path(demos).is_absolute() else spec_dir / demos
    if not file.is_file():
        yield Issue(
            loc,
            f"demo file {display_name(file)} does not exist; record or generate it first "
            "(`dexspec demos generate SPEC`)",
            severity="error" if require else "warning",
        )
        return
    from dexspec.schema.demo_cache import check_demo_file
    from dexspec.schema.demo_meta import DemoMetaError

    shown = display_name(file)
    try:
        found = check_demo_file(file)  # cached by the file's sha256 (demo_cache.py)
    except DemoMetaError as exc:
        yield Issue(loc, f"{shown}: {exc}")
        return
    meta = found.meta
    yield from _demo_header(spec, meta, loc, shown)
    want_obs, want_act = observation_size(spec), action_size(spec)
    if meta["observation_size"] != want_obs:
        yield Issue(
            loc,
            f"the demos have observations of size {meta['observation_size']} but this spec observes "
            f"{want_obs} values ({_names(observed_terms(spec))} on {spec.robot.type}); record the demos "
            "with this spec's observation terms",
        )
    if meta["action_size"] != want_act:
        yield Issue(
            loc,
            f"the demos have actions of size {meta['action_size']} but {spec.robot.type} takes "
            f"{want_act}; record the demos with this robot",
        )
    if meta["observation_size"] != want_obs or meta["action_size"] != want_act:
        return  # every step would be reported again below
    contents = found.contents  # scanned at the header's sizes, which are this spec's here
    if contents is None:
        yield Issue(loc, f"{shown}: {found.scan_error}")
        return
    if contents.steps == 0:
        yield Issue(loc, f"{shown} holds a header but no demo steps; expected the demos (`dexspec demos generate`)")
        return
    for defect in contents.defects:
        yield Issue(loc, f"{shown}: {defect}; expected finite observations and actions in [-1, 1]")
    if contents.summaries and contents.successes == 0:
        yield Issue(
            loc,
            f"none of the {contents.summaries} demos in {shown} succeeded; DAPG would imitate failures, "
            "expected demonstrations that reach the goal",
        )
    elif contents.successes < contents.summaries:
        yield Issue(
            loc,
            f"{contents.summaries - contents.successes} of the {contents.summaries} demos in {shown} did not "
            "succeed; DAPG imitates them too",
            severity="warning",
        )


def _demo_header(spec: Spec, meta: dict, loc: Loc, shown: str) -> Iterator[Issue]:
    """The task the demos were recorded for, where the header says it (files of older versions may not)."""
    for key, want in (("robot", spec.robot.type), ("object", spec.object.type)):
        got = meta.get(key)
        if got is not None and got != want:
            yield Issue(
                loc,
                f"the demos in {shown} were recorded with {key} '{got}' but this spec's {key}.type is '{want}'; "
                f"expected demos of this task",
            )
    terms = meta.get("observation_terms")
    if isinstance(terms, list) and terms != list(spec.observation.names):
        yield Issue(
            loc,
            f"the demos in {shown} observe {_names(terms)} but this spec observes "
            f"{_names(spec.observation.names)}; expected the same terms in the same order",
        )
