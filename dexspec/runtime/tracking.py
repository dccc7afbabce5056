"""Experiment tracking: each iteration's metrics row, the resolved spec and its hash, the code version and every
confirmation (with a short video where `logging.video` asks and rendering works) sent to the trackers that
`logging.backends` names (`dexspec.runtime.tracking_backends`: TensorBoard, MLflow, W&B; local and offline).

The training loop calls a `Tracking` at three points: `Tracking.open` once the loop is set up (fresh or resumed),
`Tracking.row` after each iteration's row is committed to metrics.csv, `Tracking.close` at the end. With no
backends it does nothing and imports nothing.

Resume continues the same tracked runs. RUN/tracking.json keeps each backend's run id and the last step it holds;
on a resume each backend is reopened and sent only what it lacks, so every store ends with one series, each step
once (``step`` = training env steps, metrics.csv's ``env_steps``; the iteration for an algorithm that never
samples). A killed run may have logged iterations past its last checkpoint; the resumed run recomputes them
(bit for bit, wall time aside: tests/runtime/test_kill_phases.py). TensorBoard's copy of those is purged and
replaced by the recomputed one; MLflow and W&B keep the copy they have and skip the recomputed steps.

A tracker that fails mid-run (a full disk, a server gone) is dropped with one line in train.log and on stderr:
the run goes on, its run folder stays the record.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from dexspec.core.safe_files import real_dir
from dexspec.runtime.policy import GaussianMLPPolicy
from dexspec.runtime.run_folder import RunFolder, RunFolderError, atomic_write_text
from dexspec.runtime.state import RunState
from dexspec.runtime.tracking_backends import MODULES, PACKAGES, Tracker, open_backend
from dexspec.schema import Spec
from dexspec.schema.json_text import dumps as strict_json
from dexspec.schema.run_spec import run_spec_text

TRACKING_FILE = "tracking.json"

#: ``video(spec, act_fn, out_path)``: render one episode of ``act_fn(observation, t) -> action`` to ``out_path``
#: (raises when rendering is unavailable). The runtime renders nothing itself: whoever starts the run hands it one
#: (`dexspec.launch.tasks.render_video` in simulation).
VideoFn = Callable[[Spec, Callable[[np.ndarray, int], np.ndarray], Path], None]


def check_installed(spec: Spec) -> None:
    """Refuse, in one line and before any training, a backend whose package is not installed."""
    for name in spec.logging.backends:
        if importlib.util.find_spec(MODULES[name]) is None:
            raise RunFolderError(
                f"logging.backends: {name} needs the {PACKAGES[name]} package; pip install 'dexspec[{name}]'"
            )


@dataclass
class StartInfo:
    """What a new tracked run records once (`tracking_backends.StartInfo`)."""

    name: str
    run_name: str
    spec: dict[str, Any]
    spec_yaml: str
    spec_sha256: str
    code_version: dict[str, Any] | None
    step_key: str


@dataclass
class _Open:
    tracker: Tracker
    held: int  # the highest step this store holds: later rows only


@dataclass
class Tracking:
    """The run's trackers (none: every call is a no-op)."""

    folder: RunFolder
    spec: Spec
    step_key: str = "env_steps"
    video: VideoFn | None = None
    open_: list[_Open] = field(default_factory=list)
    seen: int = 0  # confirmations already sent

    @classmethod
    def open(
        cls, spec: Spec, folder: RunFolder, spec_sha: str, run: RunState, samples: bool, video: VideoFn | None
    ) -> Tracking:
        """The trackers of ``spec``, reopened from RUN/tracking.json where it names them; what the store lacks of
        the committed metrics.csv rows (and their confirmations) is sent first. ``run``: the loop's state, set up;
        ``samples``: the algorithm samples (the step is env steps, else the iteration)."""
        tracking = cls(folder, spec, "env_steps" if samples else "iteration", video)
        tracking.seen = len(run.confirmations)
        if not spec.logging.backends:
            return tracking
        stored = _read(folder.root / TRACKING_FILE)
        rows = _committed_rows(folder)
        committed = int(rows[-1][tracking.step_key]) if rows else -1
        start = StartInfo(
            spec.name,
            folder.root.name,
            spec.model_dump(mode="json"),
            run_spec_text(spec),  # the spec.yaml the run folder holds
            spec_sha,
            run.code_version,
            tracking.step_key,
        )
        for name in spec.logging.backends:
            entry = stored.get(name)
            last = int(entry.get("last_step", -1)) if entry is not None else -1
            # TensorBoard: purge what came after the checkpoint (the resumed run logs it again)
            purge_from = min(last, committed) + 1 if entry is not None else None
            try:
                tracker = open_backend(name, folder.root, start, entry, purge_from)
                in_store = tracker.logged_through() if tracker.reopened else None
            except Exception as error:  # noqa: BLE001 - any library's failure is one line naming it
                tracking.close(None)  # those opened already
                raise RunFolderError(f"logging.backends: cannot open {name} in {folder.root}: {error}") from None
            if not tracker.reopened:
                held = -1
            elif purge_from is not None and name == "tensorboard":
                held = purge_from - 1
            else:  # MLflow, W&B: no purge; they keep what they hold and skip it when it comes again
                held = max(last, -1 if in_store is None else in_store)
            tracking.open_.append(_Open(tracker, held))
        for row in rows:
            done = [c for c in run.confirmations if c.get("iteration") == int(row["iteration"])]
            tracking._send(row, done)
        tracking._save()
        return tracking

    def row(self, row: Mapping[str, Any], run: RunState, policy: GaussianMLPPolicy) -> None:
        """An iteration's row, just committed to metrics.csv, with the confirmations it ran (and their video)."""
        if not self.open_:
            return
        fresh = run.confirmations[self.seen :]
        self.seen = len(run.confirmations)
        values = {k: float(v) for k, v in row.items() if k in self.folder.columns and _number(v)}
        self._send(values, fresh, policy)
        self._save()

    def close(self, summary: Mapping[str, Any] | None) -> None:
        """``summary``: the finished run's; None: it stopped early (interrupted, failed): resumable, tracked as
        such (MLflow: KILLED, W&B: exit code 1)."""
        for entry in self.open_:
            self._call(entry, lambda t: t.close(summary))
        self.open_ = []

    # ------------------------------------------------------------------ internals

    def _send(
        self, values: Mapping[str, float], confirmations: list[dict[str, Any]], policy: GaussianMLPPolicy | None = None
    ) -> None:
        step = int(values[self.step_key])
        wanting = [e for e in self.open_ if step > e.held]
        if not wanting:
            return
        video = self._video(confirmations, policy) if confirmations and policy is not None else None
        for entry in wanting:
            ok = self._call(entry, lambda t: t.log_row(step, values))
            for record in confirmations:
                ok = ok and self._call(entry, lambda t, r=record: t.log_confirmation(step, r, video))
            if ok:
                entry.held = step

    def _call(self, entry: _Open, send: Callable[[Tracker], None]) -> bool:
        try:
            send(entry.tracker)
            return True
        except Exception as error:  # noqa: BLE001 - a tracker never stops training
            self._note(f"tracking: {entry.tracker.name} dropped for the rest of this run ({error})")
            if entry in self.open_:
                self.open_.remove(entry)
            return False

    def _video(self, confirmations: list[dict[str, Any]], policy: GaussianMLPPolicy) -> Path | None:
        """RUN/videos/confirmation_<iteration>.mp4, the deterministic policy for one horizon; None where no video
        is asked for or rendering fails (said once, then no more videos this run)."""
        if not self.spec.logging.video or self.video is None:
            return None
        iteration = int(confirmations[-1].get("iteration", 0))
        try:
            out = real_dir(self.folder.root / "videos") / f"confirmation_{iteration}.mp4"
            out.unlink(missing_ok=True)  # a link placed there is removed, never written through
            self.video(self.spec, _act_fn(policy), out)
            return out
        except Exception as error:  # noqa: BLE001 - rendering is optional: training goes on
            self._note(f"tracking: no confirmation videos this run ({error})")
            self.video = None
            return None

    def _save(self) -> None:
        data = {e.tracker.name: {**e.tracker.ids, "last_step": e.held} for e in self.open_}
        previous = _read(self.folder.root / TRACKING_FILE)
        atomic_write_text(self.folder.root / TRACKING_FILE, strict_json(previous | data, indent=2) + "\n")

    def _note(self, line: str) -> None:
        self.folder.log_line(line)
        print(f"warning: {line}", file=sys.stderr, flush=True)


def _act_fn(policy: GaussianMLPPolicy) -> Callable[[np.ndarray, int], np.ndarray]:
    """The policy's mean action for one flat observation (`dexspec.compile.render`'s ``act_fn``)."""

    def act(obs: np.ndarray, t: int) -> np.ndarray:  # noqa: ARG001 - the step index: unused by a policy
        with torch.no_grad():
            return policy.act(torch.as_tensor(np.asarray(obs)[None], dtype=policy.dtype), None, True).numpy()[0]

    return act


def _number(value: Any) -> bool:
    return isinstance(value, bool | int | float) and value == value  # NaN: nothing to plot


def _read(path: Path) -> dict[str, dict[str, Any]]:
    """RUN/tracking.json (untrusted): {backend: {its ids, last_step}}; {} when there is none."""
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        return {}
    except (OSError, ValueError) as error:
        raise RunFolderError(f"{path}: unreadable ({error}); delete it to start new tracked runs") from None
    ok = isinstance(data, dict) and all(
        isinstance(v, dict) and isinstance(v.get("last_step", -1), int) for v in data.values()
    )
    if not ok:
        raise RunFolderError(
            f"{path}: expected {{backend: {{run ids, last_step: int}}}}; delete it to start new tracked runs"
        )
    return data


def _committed_rows(folder: RunFolder) -> list[dict[str, float]]:
    """metrics.csv's rows (as `RunFolder.start_metrics` left them: the checkpoint's), numbers only."""
    try:
        with open(folder.metrics_path, newline="") as f:
            lines = list(csv.DictReader(f))
    except FileNotFoundError:
        return []
    rows = []
    for line in lines:
        row = {}
        for key, text in line.items():
            try:
                row[key] = float(text)
            except (TypeError, ValueError):
                continue
        if "iteration" in row and "env_steps" in row:
            rows.append(row)
    return rows
