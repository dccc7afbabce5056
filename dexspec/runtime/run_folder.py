"""Files of a run folder (see RUN_FOLDER.md): atomic writes, checkpoints, metrics rows, resume bookkeeping.

Every file that a reader may open while training runs, or that a resume depends on, is written to a temporary
file and renamed into place, so a kill at any instant leaves either the old or the new version, never half of one.
The exception is metrics.csv, which grows by one row an iteration: it is appended to (rewriting it whole made every
iteration cost O(iterations so far)), and a resume cuts it back to the rows its checkpoint commits
(`RunFolder.start_metrics`), so a kill between an append and the checkpoint, or in the middle of an append, still
resumes to the bytes of an uninterrupted run.
A failed write (disk full, read-only folder) removes its temporary file and raises one `RunFolderError` naming the
file, so the folder keeps its last complete state and stays resumable.

Run folders are shared and copied around, so everything read back is untrusted: checkpoints load with
``torch.load(weights_only=True)`` (tensors, dicts, lists, numbers, strings; never arbitrary pickled objects) and are
checked for the fields a resume needs. One process writes a run folder at a time: `RunFolder.lock` takes an OS file
lock (``fcntl.flock``, Linux and macOS; on Windows no lock is taken) on ``.lock`` for the run's life.
"""

from __future__ import annotations

import csv
import errno
import hashlib
import io
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import torch

from dexspec.core.safe_files import first_link, link_error, nofollow_opener, open_nofollow, real_dir
from dexspec.schema import Spec
from dexspec.schema.json_text import dumps as strict_json
from dexspec.schema.run_spec import RUN_SPEC, resolved_yaml, run_spec_text

METRIC_COLUMNS = [
    "iteration",
    "env_steps",
    "wall_s",
    "robot_s",
    "return_mean",
    "return_std",
    "return_min",
    "return_max",
    "success_rate",
    "eval_success",
    "eval_return",
    # the evaluation rollouts' task metrics (dexspec.core.metrics), means over the rollouts
    "eval_hold",
    "eval_final_error",
    "eval_min_error",
    "eval_final_opening",
    "eval_max_opening",
    "eval_time_to_success",
    "eval_peak_object_speed",
    "eval_joint_limit_steps",
    "eval_joint_speed_steps",
    # the confirmation run, where a full pass of the evaluation triggered one (dexspec.runtime.confirm)
    "confirm_success",
    "confirm_low",
    "confirm_hold",
    "confirm_hold_low",
    "policy_std",
    "kl",
    "step_size",
    "value_loss",
    "demo_weight",
]


class RunFolderError(Exception):
    """A run folder that cannot be used as asked (corrupted checkpoint, resume without a run, ...)."""


class RunFolderIOError(RunFolderError):
    """A file of the run folder could not be written (disk full, read-only, ...): the message names file and cause."""


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a run after a complete, saved iteration. A KeyboardInterrupt, so a Hydra sweep stops too
    instead of starting its next job; the command line exits 130 with this message."""


@contextmanager
def writing(path: Path, what: str = "cannot write") -> Iterator[None]:
    """Turn an OSError while writing ``path`` into one line naming the file and the cause (the file the user knows:
    ``latest.pt``, not the temporary file it was being written through)."""
    try:
        yield
    except OSError as error:
        if error.errno == errno.ELOOP:  # O_NOFOLLOW met a link, or real_dir found one
            raise RunFolderIOError(f"{error.filename or path}: {LINK_ADVICE}") from None
        raise RunFolderIOError(f"{path}: {what} ({error.strerror or error})") from None


#: What to do about a link in a run folder; the line names the link before it.
LINK_ADVICE = (
    "is a symbolic link; dexspec never writes through links in a run folder "
    "(remove the link, or put what it points to in its place)"
)
#: The subfolders of a run folder whose entries are checked for links too.
SUBFOLDERS = ("checkpoints", "eval", ".hydra")


def refuse_links(root: Path) -> None:
    """`RunFolderError` naming the first link among the run folder's files and subfolders, before anything is
    written there: a crafted ``.lock -> victim`` or ``eval -> ../other`` would redirect a write."""
    link = first_link(root, SUBFOLDERS)
    if link is not None:
        raise RunFolderError(f"{link}: {LINK_ADVICE}")


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``path`` whole or not at all, through a fresh temporary file that is created, never opened through a
    link (``O_EXCL`` + ``O_NOFOLLOW``), and renamed over ``path`` (a rename replaces a link, never its target)."""
    tmp = path.with_name(f".{path.name}.tmp")
    with writing(path):
        if path.is_symlink():
            raise link_error(path)
        tmp.unlink(missing_ok=True)  # a stale temporary file of a killed run, or a link planted in its place
        try:
            with open(tmp, "xb", opener=nofollow_opener) as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except OSError:
            tmp.unlink(missing_ok=True)  # no stray .NAME.tmp: the old version of the file is still in place
            raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def spec_to_yaml(spec: Spec) -> str:
    """The resolved spec that ``spec_sha256`` hashes: spec.yaml without its ``format_version`` header."""
    return resolved_yaml(spec)


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


class RunFolder:
    def __init__(self, root: Path, reward_keys: list[str]):
        self.root = root
        self.checkpoints = root / "checkpoints"
        self.reward_keys = reward_keys
        self.columns = METRIC_COLUMNS + [f"reward.{k}" for k in reward_keys]
        self._lock: IO[str] | None = None

    # -------------------------------------------------------------- one writer

    def lock(self) -> None:
        """Take the run folder's writer lock for this process, or fail at once naming the process that holds it.

        An OS lock (not a pid file) so that a killed run never leaves a stale lock behind: the kernel drops it.
        First of all, a folder holding a link is refused (`refuse_links`): nothing is written into it.
        """
        path = self.root / ".lock"
        with writing(path):
            self.root.mkdir(parents=True, exist_ok=True)  # the folder itself may be a link
        refuse_links(self.root)
        try:
            import fcntl
        except ImportError:  # Windows: no lock (unsupported there); everything else works
            return
        with writing(path):
            handle = open_nofollow(path, "a+")
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.seek(0)
            holder = handle.read().strip() or "unknown"
            handle.close()
            raise RunFolderError(
                f"{self.root}: another dexspec process (pid {holder}) is writing this run folder; "
                "wait for it to finish or stop it (one writer per run folder)"
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        self._lock = handle

    def unlock(self) -> None:
        if self._lock is not None:
            self._lock.close()  # closing the file releases the flock
            self._lock = None

    @property
    def checkpoint_path(self) -> Path:
        return self.checkpoints / "latest.pt"

    def has_checkpoint(self) -> bool:
        return self.checkpoint_path.exists()

    # -------------------------------------------------------------- spec and summary

    def write_spec(self, spec: Spec) -> str:
        """spec.yaml, headed by its format version; returns ``spec_sha256`` (of the spec without the header)."""
        with writing(self.root):
            self.root.mkdir(parents=True, exist_ok=True)  # the folder itself may be a link
        atomic_write_text(self.root / RUN_SPEC, run_spec_text(spec))
        return sha256_text(spec_to_yaml(spec))

    def write_summary(self, summary: dict[str, Any]) -> None:
        atomic_write_text(self.root / "summary.json", strict_json(summary, indent=2) + "\n")

    # -------------------------------------------------------------- metrics

    @property
    def metrics_path(self) -> Path:
        return self.root / "metrics.csv"

    def metrics_line(self, row: dict[str, Any]) -> str:
        buffer = io.StringIO()
        csv.DictWriter(buffer, fieldnames=self.columns, extrasaction="ignore").writerow(
            {k: _fmt(row.get(k)) for k in self.columns}
        )
        return buffer.getvalue()

    def _header(self) -> str:
        buffer = io.StringIO()
        csv.writer(buffer).writerow(self.columns)
        return buffer.getvalue()

    def start_metrics(self, iterations: int, rows: list[dict[str, Any]] | None = None) -> None:
        """Make metrics.csv hold exactly the rows of the first ``iterations`` iterations, the ones the checkpoint
        commits, before the run appends the next: 0 on a fresh run (no file until the first row, as before), the
        checkpoint's iteration on a resume. Rows a killed run appended after its last checkpoint, and a line torn by
        the kill, are dropped, so the resumed file is the same bytes as an uninterrupted run's.

        ``rows``: a checkpoint written before metrics.csv became append-only holds every row; the file is then
        rewritten from them (whatever state it is in). Otherwise the rows are read back from the file itself, and
        a file that lost some of them (deleted, cut short by a copy) is one error naming it: those rows exist
        nowhere else.
        """
        path = self.metrics_path
        if iterations == 0:
            with writing(path):
                path.unlink(missing_ok=True)
            return
        if rows is not None:
            atomic_write_text(path, self._header() + "".join(self.metrics_line(r) for r in rows[:iterations]))
            return
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            data = b""
        except OSError as error:
            raise RunFolderIOError(f"{path}: cannot read ({error.strerror or error})") from None
        lines = data.splitlines(keepends=True)
        # a DAPG or BC run's row 0 (the cloned policy, runtime/cloned.py) comes before iteration 1's row
        row0 = int(len(lines) > 1 and lines[1].endswith(b"\n") and lines[1].split(b",", 1)[0].strip() == b"0")
        kept = lines[: iterations + 1 + row0]
        complete = [line for line in kept if line.endswith(b"\n")]
        last = kept[-1].split(b",", 1)[0] if len(complete) == iterations + 1 + row0 else b""
        if len(complete) != iterations + 1 + row0 or last.strip() != str(iterations).encode():
            found = max(len(complete) - 1 - row0, 0)
            raise RunFolderError(
                f"{path}: {found} complete rows, but the checkpoint covers {iterations} iterations; restore "
                "metrics.csv from a backup, or delete checkpoints/ to start the run over"
            )
        if len(lines) != len(kept) or data.count(b"\n") != len(kept):  # rows after the checkpoint, or a torn tail
            atomic_write_bytes(path, b"".join(kept))

    def append_metrics(self, row: dict[str, Any]) -> None:
        """Append one iteration's row to metrics.csv (the header first when the file is new): O(1) per iteration,
        flushed to disk before the checkpoint that commits it is written. A reader sees whole rows, plus at most a
        torn last line while a write is in flight (`dexspec.analysis.runs.read_metrics` skips it)."""
        path = self.metrics_path
        if not path.exists():
            atomic_write_text(path, self._header() + self.metrics_line(row))
            return
        with writing(path), open_nofollow(path, "a", newline="") as f:
            f.write(self.metrics_line(row))
            f.flush()
            os.fsync(f.fileno())

    def log_line(self, line: str) -> None:
        path = self.root / "train.log"
        with writing(path), open_nofollow(path, "a") as f:
            f.write(line + "\n")

    # -------------------------------------------------------------- checkpoints

    def make_checkpoints(self) -> None:
        """Create checkpoints/ (a real folder: a link there is refused, never written through)."""
        with writing(self.checkpoints):
            real_dir(self.checkpoints, parents=True)

    def save_checkpoint(self, state: dict[str, Any]) -> None:
        self.make_checkpoints()
        buffer = io.BytesIO()
        torch.save(state, buffer)
        atomic_write_bytes(self.checkpoint_path, buffer.getvalue())

    def load_checkpoint(self) -> dict[str, Any]:
        path = self.checkpoint_path
        if not path.exists():
            raise RunFolderError(f"{self.root}: no checkpoint to resume from ({path} does not exist)")
        advice = "delete the checkpoints/ folder to start over, or restore it from a backup"
        state = _load_untrusted(path, advice)
        problem = _checkpoint_problem(state)
        if problem:
            raise RunFolderError(f"{path}: not a dexspec checkpoint ({problem}); {advice}")
        return state


def _load_untrusted(path: Path, advice: str) -> Any:
    """``torch.load`` with ``weights_only``: a shared run folder is untrusted input, and a full unpickler runs whatever
    code the file names. dexspec checkpoints hold only tensors, dicts, lists, numbers and strings."""
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except OSError as error:
        raise RunFolderError(f"{path}: cannot read ({error.strerror or error})") from None
    except Exception as error:  # noqa: BLE001 - any unpickling failure means the same thing to the user
        reason = " ".join(str(error).split())[:200]
        more = f"; {advice}" if advice else ""
        raise RunFolderError(
            f"{path}: checkpoint is corrupted or not a dexspec checkpoint ({type(error).__name__}: {reason}){more}"
        ) from None


def load_policy_weights(path: Path) -> dict[str, Any]:
    """The policy state dict of ``checkpoints/trained.pt`` or ``hold.pt`` (the policy at a confirmed point), read as
    untrusted input like every checkpoint: tensors only, never code."""
    if not path.exists():
        raise RunFolderError(f"{path}: no such checkpoint (the run never reached '{path.stem}'?)")
    state = _load_untrusted(path, "")
    weights = state.get("policy") if isinstance(state, dict) else None
    if not isinstance(weights, dict) or not all(isinstance(v, torch.Tensor) for v in weights.values()):
        raise RunFolderError(f"{path}: not a dexspec policy checkpoint (policy should map names to tensors)")
    return weights


#: What a resume reads from a checkpoint, and the type each entry must have.
CHECKPOINT_FIELDS: dict[str, type | tuple[type, ...]] = {
    "iteration": int,
    "counters": dict,
    "spec_sha256": str,
    "policy": dict,
    "baseline": dict,
    "baseline_optimizer": dict,
    "generator": torch.Tensor,
}


#: One of these: ``tally`` (what summary.json needs of the metric rows, since metrics.csv is append-only) or, in a
#: checkpoint written before that, ``rows`` (every metric row).
OLD_OR_NEW_FIELDS: dict[str, type] = {"tally": dict, "rows": list}


def _checkpoint_problem(state: Any) -> str | None:
    """Why ``state`` is not a usable dexspec checkpoint, or None."""
    if not isinstance(state, dict):
        return f"expected a mapping, found {type(state).__name__}"
    missing = [key for key in CHECKPOINT_FIELDS if key not in state]
    if "tally" not in state and "rows" not in state:
        missing.append("tally")
    if missing:
        return f"missing {', '.join(missing)}"
    fields = {**CHECKPOINT_FIELDS, **{key: kind for key, kind in OLD_OR_NEW_FIELDS.items() if key in state}}
    for key, kind in fields.items():
        if not isinstance(state[key], kind) or isinstance(state[key], bool):
            return f"{key} should be {getattr(kind, '__name__', kind)}, found {type(state[key]).__name__}"
    if state["generator"].dtype != torch.uint8:  # torch.Generator.set_state takes a ByteTensor
        return f"generator state should be a uint8 tensor, found {state['generator'].dtype}"
    for key in ("policy", "baseline"):
        if not all(isinstance(v, torch.Tensor) for v in state[key].values()):
            return f"{key} should map parameter names to tensors"
    return None


def _fmt(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.10g}"
    return value
