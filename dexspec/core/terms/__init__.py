"""One definition of every observation, reward and success term, looked up by the name a spec uses.

Each registry maps a catalogue name to a function of a ``BatchState`` (numpy arrays over N environments), so the
batched task, the composer environment (N = 1) and the hardware task share the same arithmetic. Adding a term is
one function and one registry line; ``tests/compile/test_terms.py`` checks the registries against
``dexspec.schema.catalog``.
"""

from __future__ import annotations

from dexspec.core.terms.observation import OBSERVATION_TERMS, ObservationTerm
from dexspec.core.terms.reward import REWARD_TERMS
from dexspec.core.terms.state import BatchState, TermContext
from dexspec.core.terms.success import SUCCESS_SIGNALS, episode_success

__all__ = [
    "BatchState",
    "TermContext",
    "ObservationTerm",
    "OBSERVATION_TERMS",
    "REWARD_TERMS",
    "SUCCESS_SIGNALS",
    "episode_success",
]
