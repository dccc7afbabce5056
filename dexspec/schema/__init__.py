"""The spec language: pydantic models, units, vocabulary. Knows nothing of MuJoCo or torch."""

from dexspec.schema.models import Spec

__all__ = ["Spec"]
