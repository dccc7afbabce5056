"""What a term reads that the spec's robot and object do not provide: the site roles and named MJCF elements the
catalogue registers for each asset. A term is never tied to an object or robot by name (issue #24)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dexspec.schema import catalog

if TYPE_CHECKING:
    from dexspec.schema.models import Spec


def _names(items: object) -> str:
    return ", ".join(str(i) for i in items)  # type: ignore[union-attr]


NAME_KINDS = ("joint", "site", "body")  # param kinds that name MJCF elements of the spec's own object file


def unprovided(what: str, info: catalog.TermInfo, spec: Spec) -> str | None:
    """What the term reads that the spec's robot and object do not provide (site roles, named MJCF elements), as the
    catalogue registers them: a term is never tied to an object or robot by name."""
    robot = catalog.ASSETS[("robot", spec.robot.type)]
    obj = catalog.ASSETS[("object", spec.object.type)]
    provided = (*robot.sites, *obj.sites, *getattr(spec.object, "sites", ()))
    missing = [role for role in info.sites if role not in provided]
    if missing:
        return (
            f"{what} needs site {_names(missing)}, which robot '{robot.name}' and object '{obj.name}' do not provide"
            f" (they provide: {_names(provided) or 'none'})"
        )
    if not obj.named and any(kind in NAME_KINDS for kind in info.params.values()):
        named = _names(n for (k, n), a in catalog.ASSETS.items() if k == "object" and a.named)
        return f"{what} reads named MJCF elements, which object '{obj.name}' does not declare (use object type {named})"
    return None
