"""The front door for command-line overrides: every ``KEY=VALUE`` dexspec reads is split and classified here.

Why one module: the same string (``+algorithm.seeds=1,2``, ``hydra/launcher=joblib``, ``~sim2real``) used to be
split on ``=`` and classified by hand in about ten places, with two different tests of "is this Hydra's own key"
(``startswith("hydra")`` also caught a spec field named ``hydrant``) and two parsers with different error messages.
An `Override` is split once (`parse_override`), classified once (`Override.kind`), and checked against Hydra's
override grammar once, so the launcher, the loader, the run-folder readers and the studies agree on what an
override is and a bad one is one line wherever it is typed.

Hydra is the authority on the grammar (its ``OverridesParser``, imported on first use); this module imports no
simulator, torch or numpy (the schema layer's contract).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache
from typing import Any, Literal

from dexspec.schema.errors import Problem, SpecError

#: What an override does. ``hydra``: a setting of Hydra's own config (``hydra.launcher.n_jobs=2``,
#: ``hydra/launcher=joblib``); ``delete``: ``~KEY``; ``sweep``: a comma list or a ``range()``/``choice()``/
#: ``interval()`` for ``-m``; ``append``: ``+KEY=VALUE``/``++KEY=VALUE``; ``field``: a plain ``KEY=VALUE`` (a spec
#: field or a config group's option). The first that applies wins, in that order.
Kind = Literal["hydra", "delete", "sweep", "append", "field"]

#: How to write an override, for error messages.
EXPECTED = "expected KEY=VALUE, +KEY=VALUE, ~KEY or GROUP=OPTION"


@dataclass(frozen=True)
class Override:
    """One override as typed: ``prefix`` (``""``, ``+``, ``++`` or ``~``) + ``key`` (``group@package`` kept)
    + ``=value`` (``value`` None for a bare ``~KEY``), its `Kind`, and Hydra's parse of it (``parsed``)."""

    text: str
    key: str
    value: str | None
    kind: Kind
    prefix: str = ""
    parsed: Any = field(default=None, compare=False, repr=False)

    @property
    def name(self) -> str:
        """The key without a ``@package`` (Hydra's ``key_or_group``): the field path or the config group."""
        return self.key.partition("@")[0]

    @property
    def plain(self) -> str:
        """``key=value`` without ``+``/``++`` and without quotes around the value: how a job's override is
        recognized whichever spelling Hydra was handed (``~KEY`` keeps its ``~``)."""
        value = self.value
        if value is not None and len(value) >= 2 and value[0] == value[-1] and value[0] in "'\"":
            value = value[1:-1]
        head = f"~{self.key}" if self.prefix == "~" else self.key
        return head if value is None else f"{head}={value}"


def is_hydra_key(key: str) -> bool:
    """True for a key of Hydra's own config (``hydra``, ``hydra.run.dir``, ``hydra/launcher``), ``+``/``~`` allowed;
    a spec field that merely starts with the letters (``hydrant``) is not."""
    key = key.lstrip("+~")
    return key == "hydra" or key.startswith(("hydra.", "hydra/"))


def split_text(text: str) -> tuple[str, str, str | None]:
    """(prefix, key, value) of ``text``, lexically: the one place an override is split on ``=``. No grammar check
    (`parse_override` adds it); ``value`` is None when there is no ``=``."""
    prefix = "++" if text.startswith("++") else text[:1] if text[:1] in ("+", "~") else ""
    key, *value = text[len(prefix) :].split("=", 1)
    return prefix, key, (value[0] if value else None)


def looks_like_override(arg: str) -> bool:
    """Whether a command-line word is an override (``KEY=VALUE``, ``~KEY``) rather than a spec path: the CLI's one
    test, so ``validate``, ``show``, ``run`` and ``compile`` split ``SPEC... KEY=VALUE...`` alike."""
    prefix, _, value = split_text(arg)
    return prefix == "~" or value is not None


def quote_url(text: str) -> str:
    """``KEY=scheme://...`` with the value quoted: Hydra's grammar reads ``?``, ``&`` and ``=`` in a bare value as
    syntax, so ``hardware.port=emulator://first_order?missing=21`` would otherwise need shell-and-Hydra quoting."""
    prefix, key, value = split_text(text)
    if value is not None and "://" in value and value[:1] not in ("'", '"') and "'" not in value and "," not in value:
        return f"{prefix}{key}='{value}'"
    return text


def quote_urls(overrides: Sequence[str]) -> list[str]:
    return [quote_url(text) for text in overrides]


@cache
def _parser() -> Any:
    from hydra.core.override_parser.overrides_parser import OverridesParser

    return OverridesParser.create()


def parse_override(text: str) -> Override:
    """``text`` checked against Hydra's override grammar and classified; a `SpecError` of one line naming the
    override otherwise (too long or too deep: ``limits.py``'s bound, before the recursive grammar sees it)."""
    from hydra.errors import HydraException

    from dexspec.schema.limits import override_limit_problem

    too_much = override_limit_problem(text)
    if too_much is not None:
        raise SpecError([too_much])
    try:
        (parsed,) = _parser().parse_overrides([quote_url(text)])
    except (HydraException, ValueError) as exc:
        lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
        detail = lines[1] if len(lines) > 1 else lines[0] if lines else "syntax error"
        raise SpecError([Problem(f"not a KEY=VALUE override ({detail}); {EXPECTED}", override=text)]) from None
    prefix, key, value = split_text(text)
    kind: Kind
    if is_hydra_key(key):
        kind = "hydra"
    elif prefix == "~":
        kind = "delete"
    elif parsed.is_sweep_override():
        kind = "sweep"
    elif prefix:
        kind = "append"
    else:
        kind = "field"
    return Override(text=text, key=key, value=value, kind=kind, prefix=prefix, parsed=parsed)


def parse_overrides(overrides: Sequence[str]) -> list[Override]:
    """Every override parsed; one `SpecError` naming each bad one (all of them, not the first)."""
    out, problems = [], []
    for text in overrides:
        try:
            out.append(parse_override(text))
        except SpecError as exc:
            problems.extend(exc.items)
    if problems:
        raise SpecError(problems)
    return out


def spec_overrides(overrides: Sequence[str]) -> list[Override]:
    """The overrides that change the spec (Hydra's own settings left out), parsed."""
    return [o for o in parse_overrides(overrides) if o.kind != "hydra"]
