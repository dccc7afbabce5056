"""A run folder's spec.yaml: how a run records the spec it trained under, and the one reader of it.

A run writes its resolved spec (every default filled in, units in SI, no defaults list) headed by the format it is
written in (``format_version: N``, `dexspec.schema.migrate`). Evaluation, diff, report and resume all read it back
through `read_run_spec`: a spec.yaml without the header is format 1 (written before formats were versioned) and is
migrated, a newer format than this dexspec reads is refused, and anything else wrong (not UTF-8, not YAML, not a
valid spec) is one `RunSpecError` line naming the file. It is plain schema code (no Hydra: a resolved spec has no
defaults list to compose), so the analysis layer reads runs without the launcher.

``spec_sha256`` is the hash of `resolved_yaml`, the file without its header: the same experiment hashes the same
in every format whose content did not change (see `dexspec.schema.migrate`).
"""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import ValidationError

from dexspec.schema.limits import text_limit_problem
from dexspec.schema.migrate import FORMAT_VERSION, KEY, UNVERSIONED, FormatVersionError, upgrade
from dexspec.schema.models import Spec

#: The file in a run folder (and in its eval/ folder) that holds the resolved spec.
RUN_SPEC = "spec.yaml"


class RunSpecError(ValueError):
    """A run folder's spec.yaml that cannot be read as a spec: ``WHERE: message``, one line naming the file (``where``
    is the path, or path:line:col; each layer reports it in its own error type)."""

    def __init__(self, where: object, message: str):
        super().__init__(f"{where}: {message}")
        self.where, self.message = str(where), message


def resolved_yaml(spec: Spec) -> str:
    """The resolved spec as YAML, fields in schema order, without the format header: what ``spec_sha256`` hashes."""
    return yaml.safe_dump(spec.model_dump(mode="json"), sort_keys=False)


def run_spec_text(spec: Spec) -> str:
    """What a run folder's spec.yaml holds: the format header, then `resolved_yaml`."""
    return f"{KEY}: {FORMAT_VERSION}\n{resolved_yaml(spec)}"


def read_run_spec(path: Path) -> Spec:
    """The spec a run folder recorded: ``path`` is the run folder or a spec.yaml in it (eval/spec.yaml too).

    Unversioned means format 1, earlier formats are migrated (`migrate.upgrade`), and every problem is one
    `RunSpecError` line naming the file: the folder is untrusted input (copied, edited, damaged).
    """
    path = Path(path)
    if path.is_dir():
        path = path / RUN_SPEC
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as error:
        raise RunSpecError(path, f"not UTF-8 text (byte {error.start}: {error.reason}); the file is damaged") from None
    except OSError as error:
        raise RunSpecError(path, f"cannot read ({error.strerror or error})") from None
    too_big = text_limit_problem(text, str(path))
    if too_big is not None:
        raise RunSpecError(too_big.where, too_big.message)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else str(path)
        raise RunSpecError(where, f"not valid YAML ({getattr(error, 'problem', None) or error})") from None
    if not isinstance(data, dict):
        raise RunSpecError(path, f"expected a mapping of spec fields (a resolved spec), found {type(data).__name__}")
    if "defaults" in data:
        raise RunSpecError(path, "a spec with a defaults list, not a run's resolved spec (dexspec run writes one)")
    try:
        current = upgrade(data, unversioned=UNVERSIONED)
    except FormatVersionError as error:
        raise RunSpecError(path, str(error)) from None
    try:
        return Spec.model_validate(current)
    except ValidationError as error:
        problems = "; ".join(f"{'.'.join(str(p) for p in e['loc']) or '(top)'}: {e['msg']}" for e in error.errors())
        raise RunSpecError(path, f"not a valid resolved spec ({problems})") from None
