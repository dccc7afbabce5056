"""The front door for specs (issue #20): a job's spec is composed once by dexspec, and overrides are split and
classified in one module (`dexspec.schema.overrides`)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from conftest import REPO, SPECS

from dexspec.launch import hydra_app
from dexspec.launch.jobs import load_jobs
from dexspec.runtime import trainer
from dexspec.schema import compose, loader
from dexspec.schema.errors import SpecError
from dexspec.schema.overrides import is_hydra_key, looks_like_override, parse_override

FRONT_DOOR = Path("dexspec/schema/overrides.py")


def _spy_compositions(monkeypatch) -> list[tuple[str, ...]]:
    """Every composition of a spec dexspec asks Hydra for (the loader's one entry), by its overrides."""
    calls: list[tuple[str, ...]] = []
    original = compose.compose_with_defaults

    def counting(path, overrides, **kwargs):
        calls.append(tuple(overrides))
        return original(path, overrides, **kwargs)

    monkeypatch.setattr(compose, "compose_with_defaults", counting)  # compose_spec_dict's
    monkeypatch.setattr(loader, "compose_with_defaults", counting)  # load_spec's and check_spec's
    return calls


def test_a_two_job_multirun_composes_each_job_once(monkeypatch, tmp_path) -> None:
    """`dexspec run -m seed=0,1`: two compositions of the spec, one per job, and the spec each job trains is the one
    composed for it (Hydra's own per-job composition, for its run folder and .hydra/, is Hydra's and not counted)."""
    calls = _spy_compositions(monkeypatch)
    trained: list[int] = []

    def fake_train(spec, run_dir, factory, **kwargs) -> dict:  # the front door is under test, not training
        trained.append(spec.seed)
        return {}

    monkeypatch.setattr(trainer, "train", fake_train)
    monkeypatch.chdir(tmp_path)
    folders = hydra_app.launch(SPECS / "valve_npg.yaml", ["seed=0,1", "algorithm.iterations=1"], multirun=True)
    assert len(folders) == 2 and sorted(trained) == [0, 1]
    assert sorted(calls) == [("seed=0", "algorithm.iterations=1"), ("seed=1", "algorithm.iterations=1")]


def test_load_jobs_composes_and_validates_each_job_once(monkeypatch) -> None:
    calls = _spy_compositions(monkeypatch)
    jobs = load_jobs(SPECS / "valve_npg.yaml", ["reward=r1,r2", "hydra.launcher.n_jobs=2"], multirun=True)
    assert [job.overrides for job in jobs] == [("reward=r1",), ("reward=r2",)]
    assert [job.spec.name for job in jobs] == [jobs[0].spec.name] * 2
    assert calls == [("reward=r1",), ("reward=r2",)]
    assert all(job.base is not None and "reward" in job.base for job in jobs)  # for hydra_form, no 2nd compose


def test_a_bad_job_names_itself_and_keeps_usage(tmp_path) -> None:
    with pytest.raises(SpecError) as exc:
        load_jobs(tmp_path / "missing.yaml", [])
    assert exc.value.usage and "no such spec file" in exc.value.errors[0]


@pytest.mark.parametrize(
    ("text", "key", "value", "kind"),
    [
        ("algorithm.step_size=0.1", "algorithm.step_size", "0.1", "field"),
        ("reward=r1", "reward", "r1", "field"),
        ("+randomization.friction=[0.8,1.2]", "randomization.friction", "[0.8,1.2]", "append"),
        ("++evaluation.stop_on=hold", "evaluation.stop_on", "hold", "append"),
        ("~sim2real", "sim2real", None, "delete"),
        ("seed=0,1,2", "seed", "0,1,2", "sweep"),
        ("seed=range(0,3)", "seed", "range(0,3)", "sweep"),
        ("+seed=0,1", "seed", "0,1", "sweep"),
        ("hydra/launcher=joblib", "hydra/launcher", "joblib", "hydra"),
        ("hydra.launcher.n_jobs=2", "hydra.launcher.n_jobs", "2", "hydra"),
        (
            "hardware.port=emulator://first_order?missing=21",
            "hardware.port",
            "emulator://first_order?missing=21",
            "field",
        ),
    ],
)
def test_parse_override_splits_and_classifies_once(text, key, value, kind) -> None:
    override = parse_override(text)
    assert (override.key, override.value, override.kind, override.text) == (key, value, kind, text)


def test_one_hydra_key_test() -> None:
    assert is_hydra_key("hydra") and is_hydra_key("+hydra.run.dir") and is_hydra_key("hydra/launcher")
    assert not is_hydra_key("hydrant.x") and not is_hydra_key("reward")
    assert parse_override("hydrant=1").kind == "field"  # `startswith("hydra")` took it for Hydra's own key


def test_a_bad_override_is_one_line_naming_it() -> None:
    with pytest.raises(SpecError) as exc:
        parse_override("algorithm.step_size=[0.1")
    (line,) = exc.value.errors
    assert "algorithm.step_size=[0.1" in line and "not a KEY=VALUE override" in line and "\n" not in line


def test_command_line_words() -> None:
    assert looks_like_override("seed=1") and looks_like_override("~sim2real")
    assert not looks_like_override("specs/valve_npg.yaml")


def _splits_on_equals(tree: ast.AST) -> list[int]:
    """Lines that split a string on ``=`` (``split``/``rsplit``/``partition``/``rpartition``) or strip override
    prefixes (``lstrip("+~")``, ``lstrip("+")``) by hand."""
    found = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.args):
            continue
        first = node.args[0]
        if not (isinstance(first, ast.Constant) and isinstance(first.value, str)):
            continue
        name, arg = node.func.attr, first.value
        if (name in ("split", "rsplit", "partition", "rpartition") and arg == "=") or (
            name == "lstrip" and arg.strip("+~") == "" and arg
        ):
            found.append(node.lineno)
    return found


def test_overrides_are_split_in_one_place() -> None:
    """`git grep 'split("="'` over the product finds the front door only (an AST scan, so a spelling with other
    quotes or partition() is found too)."""
    hits = {}
    for root in ("dexspec", "hydra_plugins"):
        for file in sorted((REPO / root).rglob("*.py")):
            lines = _splits_on_equals(ast.parse(file.read_text(encoding="utf-8")))
            if lines:
                hits[str(file.relative_to(REPO))] = lines
    assert set(hits) == {str(FRONT_DOOR)}, hits
