"""metrics.csv grows by appending and the checkpoint does not grow with the run, while a kill anywhere (between an
append and the checkpoint, in the middle of an append) still resumes to the metrics of an uninterrupted run, and
run folders written before (checkpoints holding every row) still resume."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
import torch

from dexspec.runtime.run_folder import RunFolder, RunFolderError
from dexspec.runtime.trainer import train
from runtime.toy_task import PointReachTask


def toy_factory(spec, n, task=None):
    return task or PointReachTask(64)


def rows(run: Path) -> list[dict[str, str]]:
    with open(run / "metrics.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


class Killed(BaseException):
    """Stands for SIGKILL: nothing of the trainer's error handling runs for it."""


def test_tail_f_on_metrics_csv_sees_every_row(tmp_path, toy_spec, monkeypatch):
    """A reader that opened metrics.csv after the first iteration (``tail -f``, a live plot) keeps reading the same
    file to the end of the run: rows are appended, the file is never replaced under it."""
    run = tmp_path / "run"
    opened: list = []
    log_line = RunFolder.log_line

    def open_after_first_row(self, line: str) -> None:
        if not opened and (run / "metrics.csv").exists():
            opened.append(open(run / "metrics.csv", newline=""))
        log_line(self, line)

    monkeypatch.setattr(RunFolder, "log_line", open_after_first_row)
    train(toy_spec, run, toy_factory, quiet=True)
    with opened[0] as reader:
        assert reader.read() == (run / "metrics.csv").read_bytes().decode()
    assert len(rows(run)) == toy_spec.algorithm.iterations


def test_checkpoint_size_does_not_grow_with_the_iterations(tmp_path, toy_spec, monkeypatch):
    sizes: list[int] = []
    save = RunFolder.save_checkpoint

    def measure(self, state) -> None:
        save(self, state)
        sizes.append(self.checkpoint_path.stat().st_size)

    monkeypatch.setattr(RunFolder, "save_checkpoint", measure)
    train(toy_spec, tmp_path / "run", toy_factory, quiet=True)
    assert len(sizes) > 10
    # torch.save pads its zip records to 256-byte steps (a confirmation record may add one); every metric row kept in
    # the checkpoint would add ~600 bytes an iteration, 8 kB over this run
    assert max(sizes) - sizes[0] <= 1024, sizes


@pytest.mark.slow
@pytest.mark.parametrize("torn_tail", [False, True], ids=["after-append", "mid-append"])
def test_kill_between_metrics_append_and_checkpoint_resumes_identically(tmp_path, toy_spec, monkeypatch, torn_tail):
    reference = tmp_path / "reference"
    train(toy_spec, reference, toy_factory, quiet=True)

    run = tmp_path / "run"
    save = RunFolder.save_checkpoint

    def killed_at_the_sixth(self, state) -> None:
        if state["iteration"] == 6:
            if torn_tail:  # the kill also tore the next row's write in half
                with open(self.metrics_path, "a", newline="") as f:
                    f.write("7,448,1.2,0.3")
            raise Killed
        save(self, state)

    monkeypatch.setattr(RunFolder, "save_checkpoint", killed_at_the_sixth)
    with pytest.raises(Killed):
        train(toy_spec, run, toy_factory, quiet=True)
    assert len(rows(run)) == 6 + torn_tail  # the 6th row is on disk, its checkpoint is not (+ the torn 7th)
    monkeypatch.setattr(RunFolder, "save_checkpoint", save)
    summary = train(toy_spec, run, toy_factory, resume=True, quiet=True)
    assert summary["finished"] and rows(run) == rows(reference)


@pytest.mark.slow
def test_checkpoint_from_before_append_only_metrics_still_resumes(tmp_path, toy_spec, monkeypatch):
    """A checkpoint holding every row and no tally (dexspec before this change) resumes, metrics.csv rewritten from
    its rows whatever the file holds, to the metrics and summary of an uninterrupted run."""
    reference = tmp_path / "reference"
    expected = train(toy_spec, reference, toy_factory, quiet=True)
    run = tmp_path / "run"
    save = RunFolder.save_checkpoint

    def killed_at_the_sixth(self, state) -> None:
        if state["iteration"] == 6:
            raise Killed
        save(self, state)

    monkeypatch.setattr(RunFolder, "save_checkpoint", killed_at_the_sixth)
    with pytest.raises(Killed):
        train(toy_spec, run, toy_factory, quiet=True)
    monkeypatch.setattr(RunFolder, "save_checkpoint", save)
    path = run / "checkpoints" / "latest.pt"
    state = torch.load(path, weights_only=True)
    with open(reference / "metrics.csv", newline="") as f:  # the rows as the old trainer kept them
        state["rows"] = [{k: (float(v) if v else None) for k, v in r.items()} for r in list(csv.DictReader(f))[:5]]
    del state["tally"]
    torch.save(state, path)
    (run / "metrics.csv").write_text("iteration\n1\n")  # whatever the file holds: the checkpoint's rows win
    summary = train(toy_spec, run, toy_factory, resume=True, quiet=True)
    assert summary["finished"] and rows(run) == rows(reference)
    for key in ("final_eval_success", "final_eval", "final_return", "best_return"):
        assert summary[key] == expected[key], key


def test_metrics_csv_missing_rows_the_checkpoint_covers_is_one_clear_error(tmp_path, toy_spec):
    run = tmp_path / "run"
    short = toy_spec.model_copy(update={"algorithm": toy_spec.algorithm.model_copy(update={"iterations": 3})})
    train(short, run, toy_factory, quiet=True)
    lines = (run / "metrics.csv").read_bytes().decode().splitlines(keepends=True)
    (run / "metrics.csv").write_bytes("".join(lines[:3]).encode())  # header + 2 of the 3 rows
    with pytest.raises(RunFolderError) as failure:
        train(short, run, toy_factory, resume=True, quiet=True)
    message = str(failure.value)
    assert "\n" not in message and "metrics.csv: 2 complete rows" in message and "covers 3 iterations" in message
