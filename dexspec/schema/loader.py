"""Load a spec file (a Hydra primary config) into a validated `Spec`.

INTERIM: the foundation issue replaces this with line-number-aware error reporting; the signature stays.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from .models import Spec


class SpecError(Exception):
    """An invalid spec; ``errors`` holds one human-readable line per problem (FILE:LINE:COL: path: message)."""

    def __init__(self, errors: list[str]):
        super().__init__("\n".join(errors))
        self.errors = errors


def compose_spec_dict(path: str | Path, overrides: Sequence[str] = ()) -> dict:
    """Resolve the spec's Hydra defaults and the overrides into one plain dict."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    path = Path(path).resolve()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(path.parent), version_base=None):
        cfg = compose(config_name=path.stem, overrides=list(overrides))
    return OmegaConf.to_container(cfg, resolve=True)


def load_spec(path: str | Path, overrides: Sequence[str] = ()) -> Spec:
    """Compose, validate, and make relative file references (demos) absolute against the spec's folder."""
    path = Path(path).resolve()
    data = compose_spec_dict(path, overrides)
    spec = Spec.model_validate(data)
    demos = spec.algorithm.dapg.demos
    if demos and not Path(demos).is_absolute():
        spec.algorithm.dapg.demos = str((path.parent / demos).resolve())
    return spec
