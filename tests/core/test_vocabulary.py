"""The spec language's term vocabulary and the docs table are what the term declarations generate."""

from __future__ import annotations

from conftest import REPO

from dexspec.core.terms import vocabulary
from dexspec.core.terms.observation import OBSERVATION_TERMS
from dexspec.core.terms.reward import REWARD_FACTS, REWARD_SITES, REWARD_TERMS
from dexspec.schema import catalog

STALE = "stale: run `python -m dexspec.core.terms.vocabulary` after changing a term declaration"


def test_vocabulary_json_is_generated_from_the_declarations() -> None:
    assert vocabulary.VOCABULARY_JSON.read_text() == vocabulary.vocabulary_text(), STALE


def test_docs_table_is_generated_from_the_declarations() -> None:
    docs = (REPO / "docs" / "spec_format.md").read_text()
    assert vocabulary.docs_table() in docs, STALE


def test_the_schema_catalogue_reads_the_same_terms() -> None:
    assert list(catalog.REWARD_TERMS) == list(REWARD_TERMS) == list(REWARD_FACTS)
    assert list(catalog.OBSERVATION_TERMS) == list(OBSERVATION_TERMS)
    assert catalog.REWARD_TERMS["object_angle_within"].params == {"threshold": "angle"}
    assert catalog.term_size("last_action", "sawyer_dclaw") == 10 and catalog.term_size("handle_position", "dclaw") == 3
    assert REWARD_SITES == {"arm_handle_distance": ("wrist", "handle")}
