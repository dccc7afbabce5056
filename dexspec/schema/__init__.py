"""The spec language: pydantic models, units, vocabulary. Knows nothing of MuJoCo or torch."""

from .models import Spec

__all__ = ["Spec"]
