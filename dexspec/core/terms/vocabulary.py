"""The term vocabulary the spec language reads, generated from the term declarations.

``python -m dexspec.core.terms.vocabulary`` rewrites ``dexspec/schema/vocabulary.json`` (names, docs, params,
needed observations, site roles, observation sizes) and the vocabulary table of ``docs/spec_format.md`` from
``OBSERVATION_TERMS``, ``REWARD_FACTS`` and ``SUCCESS_FACTS``; ``tests/core/test_vocabulary.py`` fails while either
file differs from what this module generates, so a term cannot exist in one place only.
"""

from __future__ import annotations

import sys
from pathlib import Path

from dexspec.core.terms.declare import TermFacts
from dexspec.core.terms.observation import BUILTIN_OBSERVATION_TERMS, OBSERVATION_TERMS
from dexspec.core.terms.reward import BUILTIN_REWARD_TERMS, REWARD_FACTS
from dexspec.core.terms.success import SUCCESS_FACTS
from dexspec.schema.json_text import dumps as strict_json

PACKAGE = Path(__file__).resolve().parents[2]
VOCABULARY_JSON = PACKAGE / "schema" / "vocabulary.json"
DOCS_TABLE_START, DOCS_TABLE_END = "<!-- vocabulary: generated -->", "<!-- /vocabulary -->"


def vocabulary() -> dict[str, dict[str, dict]]:
    """The built-in terms' facts (plugins ship their own file, `plugin_facts`)."""
    observation = {
        name: {**OBSERVATION_TERMS[name].facts.as_json(), "size": OBSERVATION_TERMS[name].facts.size}
        for name in BUILTIN_OBSERVATION_TERMS
    }
    return {
        "observation": observation,
        "reward": {name: REWARD_FACTS[name].as_json() for name in BUILTIN_REWARD_TERMS},
        "success": {name: facts.as_json() for name, facts in SUCCESS_FACTS.items()},
    }


def plugin_facts(module: str) -> tuple[Path, str]:
    """Where a plugin's facts file goes (beside ``module``) and its text: what ``module``'s declarations say."""
    from dexspec.core.terms.plugins import import_declarations
    from dexspec.schema.plugins import facts_path

    path = facts_path(module)
    if path is None:
        raise SystemExit(f"error: module '{module}' not found (is its package installed, or on PYTHONPATH?)")
    declared = import_declarations(module)
    if not declared:
        raise SystemExit(f"error: module '{module}' declares no reward or observation term")
    return path, strict_json(declared, indent=2) + "\n"


def installed_listing() -> str:
    """Every term a spec can name here, built in or from an installed plugin, with the package declaring it."""
    from dexspec.schema import catalog

    lines = []
    for field, terms in (
        ("observation.terms", catalog.OBSERVATION_TERMS),
        ("reward.*.term", catalog.REWARD_TERMS),
        ("success.signal", catalog.SUCCESS_SIGNALS),
    ):
        lines.append(f"{field}:")
        lines += [f"  {name:<24} [{info.package}]  {info.doc}" for name, info in terms.items()]
    lines += [f"refused: {line}" for line in catalog.PLUGINS.problems]
    return "\n".join(lines) + "\n"


def vocabulary_text() -> str:
    return strict_json(vocabulary(), indent=2) + "\n"


def _cell(name: str, facts: TermFacts) -> str:
    kinds = {"angle": "an angle", "joint": "a joint name", "site": "a site name", "body": "a body name"}
    notes = [f"param `{p}`, {kinds.get(kind, 'a number')}" for p, kind in facts.params.items()]
    if facts.sites:
        notes.append("needs site " + " and ".join(f"`{s}`" for s in facts.sites))
    return f"`{name}`" + (f" ({'; '.join(notes)})" if notes else "")


def docs_table() -> str:
    rows = [
        ("observation.terms", {n: OBSERVATION_TERMS[n].facts for n in BUILTIN_OBSERVATION_TERMS}),
        ("reward.*.term", {n: REWARD_FACTS[n] for n in BUILTIN_REWARD_TERMS}),
        ("success.signal", SUCCESS_FACTS),
    ]
    lines = [DOCS_TABLE_START, "", "| field | names |", "|---|---|"]
    lines += [f"| `{field}` | {', '.join(_cell(n, f) for n, f in facts.items())} |" for field, facts in rows]
    lines += ["| `action.mode` | `position`, `velocity`, `acceleration`, `torque`, `torque_rate` |", "", DOCS_TABLE_END]
    return "\n".join(lines)


def docs_with_table(text: str) -> str:
    """``text`` (docs/spec_format.md) with its generated vocabulary table replaced by the current one."""
    start, end = text.index(DOCS_TABLE_START), text.index(DOCS_TABLE_END) + len(DOCS_TABLE_END)
    return text[:start] + docs_table() + text[end:]


def main(argv: list[str] | None = None) -> int:
    """No argument: regenerate the built-in vocabulary; ``--plugin MODULE``: write that plugin module's facts file;
    ``--installed``: list every term available here, marked with its package."""
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["--installed"]:
        sys.stdout.write(installed_listing())
        return 0
    if args[:1] == ["--plugin"] and len(args) == 2:
        path, text = plugin_facts(args[1])
        path.write_text(text)
        print(f"wrote {path}")
        return 0
    if args:
        print("usage: python -m dexspec.core.terms.vocabulary [--installed | --plugin MODULE]", file=sys.stderr)
        return 2
    VOCABULARY_JSON.write_text(vocabulary_text())
    docs = PACKAGE.parent / "docs" / "spec_format.md"
    if docs.is_file():
        docs.write_text(docs_with_table(docs.read_text()))
    print(f"wrote {VOCABULARY_JSON}" + (f" and the vocabulary table of {docs}" if docs.is_file() else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
