"""Spec format versions, and the steps that bring a spec written in an earlier format to the current one.

A spec names the format it is written in with ``format_version`` (an integer; `dexspec show` writes it at the top,
a run folder's spec.yaml records it). What a missing key means depends on who wrote the file:

- a user's spec file without it is read in the current format (no shipped or hand-written spec needs the line);
- a run folder's spec.yaml without it was written before the format had versions: format 1
  (`dexspec.schema.run_spec.read_run_spec` says so before migrating it).

`upgrade` applies `STEPS` one after the other to the plain dict, version n to n + 1, so a run folder of any earlier
format loads, evaluates and diffs under today's schema. Each step is a pure function on the plain dict (no I/O, no
models: it must still work when the models have moved on), with a docstring saying what changed and why, and a
test of its own. A format newer than this dexspec knows is refused, never guessed at.

The version is not part of the spec's hash (``spec_sha256``): it says how to read the file, not what is trained,
so the same experiment hashes the same in every format whose content did not change. A step that changes content
(renames a field, say) changes the migrated spec's hash; `dexspec eval` then reports the old run's checkpoint as
trained under another spec, which is why such a step needs a note in docs/spec_format.md.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

#: The format this dexspec writes, and the only one its models read (earlier ones are migrated to it first).
FORMAT_VERSION = 2
#: A run folder's spec.yaml without ``format_version``: written before formats were versioned.
UNVERSIONED = 1
#: The key, always first in a file that writes it.
KEY = "format_version"


class FormatVersionError(ValueError):
    """A ``format_version`` this dexspec cannot read (newer than it knows, or not a format number at all)."""


def _v1_to_v2(data: dict[str, Any]) -> dict[str, Any]:
    """Format 1 -> 2: the spec says which format it is written in.

    Format 1 is every spec.yaml a run wrote before formats were versioned; its fields are format 2's, so only the
    version is added (first, where format 2 files write it). The content is left as it is, so an old run's
    spec.yaml migrates to the same resolved spec, and the same ``spec_sha256``, that its checkpoint recorded.
    """
    return {KEY: 2, **{key: value for key, value in data.items() if key != KEY}}


#: ``STEPS[n - 1]`` takes a format-n dict to format n + 1; ``len(STEPS) == FORMAT_VERSION - 1``.
STEPS: tuple[Callable[[dict[str, Any]], dict[str, Any]], ...] = (_v1_to_v2,)
if len(STEPS) != FORMAT_VERSION - 1:  # a new format needs its step (and a step its format number)
    raise ImportError("schema.migrate: one step per format version expected")


def supported() -> str:
    """The formats this dexspec reads, as a message says it."""
    return f"format versions {UNVERSIONED} to {FORMAT_VERSION}"


def version_of(data: dict[str, Any], unversioned: int = FORMAT_VERSION) -> int:
    """The format ``data`` is written in (``unversioned`` when it does not say), or `FormatVersionError` with one
    line saying what was found and what this dexspec reads."""
    if KEY not in data:
        return unversioned
    version = data[KEY]
    if isinstance(version, bool) or not isinstance(version, int) or version < UNVERSIONED:
        raise FormatVersionError(f"{KEY}: expected a whole number ({supported()}), got {version!r}")
    if version > FORMAT_VERSION:
        raise FormatVersionError(
            f"{KEY} {version} is newer than this dexspec reads ({supported()}); it was written by a later dexspec: "
            "upgrade dexspec to read it"
        )
    return version


def upgrade(data: dict[str, Any], unversioned: int = FORMAT_VERSION) -> dict[str, Any]:
    """``data`` in the current format: a new dict, the steps from its own format applied in order (``data`` is not
    changed). `FormatVersionError` for a format this dexspec cannot read."""
    version = version_of(data, unversioned)
    out = dict(data)
    for step in STEPS[version - 1 :]:
        out = step(out)
    out.setdefault(KEY, FORMAT_VERSION)
    return out
