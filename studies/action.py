"""The action-mode study's rows (studies/results/PREREGISTRATION.md, study 2, and issue 25's additions).

- learning: position against each mode (the registered rows), and the paper's "harder to learn when controlling
  higher order derivatives" pairwise: velocity vs acceleration, torque vs torque_rate (the higher derivative
  expected slower: more env steps to confirmed trained);
- vibration under random actions at matched amplitude (every mode matched to the smallest full-scale RMS motion,
  `metrics.random_action_vibration`; each note prints both modes' scale and achieved RMS) and of the trained policies;
- the paper's own measure, absolute (`vibration.paper_fourier_measure`): position against each mode over episodes.
"""

from __future__ import annotations

import dataclasses

from studies import metrics as sm
from studies.registration import FOURIER_FAMILY, HIGHER_ORDER_FAMILY
from studies.verdicts import Finding, judge

VIBRATION_CLAIM = "position induces the fewest vibrations"
HIGHER_ORDER_CLAIM = "harder to learn when controlling higher order derivatives"
HIGHER_ORDER_PAIRS = (("velocity", "acceleration"), ("torque", "torque_rate"))  # (lower order, higher order)
FOURIER_METRIC = "paper's absolute Fourier measure, random actions"


def action_findings(runs: list[sm.StudyRun], specs: dict) -> tuple[list[Finding], dict]:
    """Every row of the action study from its runs and the modes' specs (``specs``: mode -> Spec, position first)."""
    g = sm.by_label(runs)
    others = [m for m in specs if m != "position"]
    out = [sm.learning_finding("action", "position learns best", g, "position", m) for m in others]
    out += higher_order_findings(g)
    random = sm.random_action_vibration(specs)
    per_run = sm.trained_policy_metrics(runs)
    for metric, label in (("high_band_share", "high-band (>2 Hz) share of joint motion"), ("jerk", "RMS joint jerk")):
        for m in others:
            out.append(
                judge(
                    "action",
                    VIBRATION_CLAIM,
                    f"{label}, random actions at matched amplitude",
                    ("position", random["position"][metric]),
                    (m, random[m][metric]),
                    "higher",
                    unit_of_n="episodes",
                    note=f"{sm.amplitude_note(random, 'position')}; {sm.amplitude_note(random, m)}",
                )
            )
            out.append(
                judge(
                    "action",
                    VIBRATION_CLAIM,
                    f"{label}, trained policies",
                    ("position", sm.metric_values(g["position"], per_run, metric)),
                    (m, sm.metric_values(g[m], per_run, metric)),
                    "higher",
                )
            )
    out += fourier_findings(random, others)
    return out, {"random_actions": random, "trained_policies": per_run}


def higher_order_findings(groups: dict[str, list[sm.StudyRun]]) -> list[Finding]:
    """Env steps to confirmed trained, each higher-order mode against the mode one derivative below it (expected:
    more steps), in their own family."""
    return [
        dataclasses.replace(
            sm.learning_finding("action", HIGHER_ORDER_CLAIM, groups, low, high), family=HIGHER_ORDER_FAMILY
        )
        for low, high in HIGHER_ORDER_PAIRS
    ]


def fourier_findings(random: dict, others: list[str]) -> list[Finding]:
    """The paper's absolute Fourier measure (full-scale random actions, per episode), position vs each mode: the
    paper expects every other mode higher (more vibration)."""
    return [
        judge(
            "action",
            VIBRATION_CLAIM,
            FOURIER_METRIC + " (rad, full scale, no amplitude match)",
            ("position", random["position"]["paper_fourier"]),
            (m, random[m]["paper_fourier"]),
            "higher",
            unit_of_n="episodes",
            note=f"full-scale RMS motion: position {random['position']['full_scale_rms']:.3f} rad, {m} "
            f"{random[m]['full_scale_rms']:.3f} rad (absolute: amplitude counts)",
            family=FOURIER_FAMILY,
        )
        for m in others
    ]
