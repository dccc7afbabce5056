"""What the spec language needs to know of a term, declared beside the term's function.

A term is one function plus a `TermFacts` in the same declaration (``reward.py``, ``observation.py``,
``success.py``). The spec language cannot import numpy, so it reads these facts from a generated file,
``dexspec/schema/vocabulary.json`` (``python -m dexspec.core.terms.vocabulary`` rewrites it and the vocabulary
table of ``docs/spec_format.md``; ``tests/core/test_vocabulary.py`` fails while either is stale).
"""

from __future__ import annotations

from dataclasses import dataclass, field

#: param kinds: "angle" (units parsed), "float", "int", and names of the object's MJCF elements, checked against the
#: compiled file by `dexspec validate`: "joint" (the state joint), "site", "body"
NAME_PARAMS = ("joint", "site", "body")
OBJECT_STATE = ("object_angle", "goal_distance", "object_angle_sincos")  # observations that carry the object angle
OBJECT_POSE = ("object_pose", "object_orientation_error")  # observations that carry a free object's orientation


@dataclass(frozen=True)
class TermFacts:
    """A term's documentation and what validation checks about it."""

    doc: str
    params: dict[str, str] = field(default_factory=dict)  # param name -> kind ("angle", "float", "int", NAME_PARAMS)
    needs_any: tuple[str, ...] = ()  # a spec using the term must observe one of these
    # Observation terms: dimensions in the observation vector, an int, "joints" (one per robot joint) or "action"
    # (one per action dimension). Demo files and the scripted controllers' slicing are checked against these.
    size: int | str = 1
    # Model site roles the term reads (the task computes kinematics only then). What a term needs of the object and
    # robot is said by these and by its NAME_PARAMS params, never by a type name: `dexspec validate` refuses a spec
    # whose robot and object (the catalogue's assets, ``schema/catalog.py``) do not provide them.
    sites: tuple[str, ...] = ()

    def as_json(self) -> dict:
        out: dict = {"doc": self.doc}
        if self.params:
            out["params"] = dict(self.params)
        if self.needs_any:
            out["needs_any"] = list(self.needs_any)
        if self.sites:
            out["sites"] = list(self.sites)
        return out
