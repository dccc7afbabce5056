"""The building blocks of every spec section: strict models (no unknown keys, no NaN) and ranges written as
``[low, high]``."""

from __future__ import annotations

from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, GetJsonSchemaHandler, model_validator
from pydantic.json_schema import JsonSchemaValue
from pydantic_core import core_schema as cs

from dexspec.schema.units import _ANGLE_SCHEMA, Angle


class StrictModel(BaseModel):
    # allow_inf_nan=False: a NaN weight, step size or friction range trains a NaN policy that exits 0.
    model_config = ConfigDict(extra="forbid", validate_default=True, allow_inf_nan=False)


class Range(StrictModel):
    """A closed interval ``[low, high]``; written in YAML as a two-element list or a mapping."""

    low: float
    high: float

    @model_validator(mode="before")
    @classmethod
    def _from_list(cls, value: object) -> object:
        if isinstance(value, (list, tuple)):
            if len(value) != 2:
                raise ValueError(f"expected [low, high], got a list of {len(value)} items")
            return {"low": value[0], "high": value[1]}
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return {"low": value, "high": value}
        return value

    @model_validator(mode="after")
    def _ordered(self) -> Range:
        if self.low > self.high:
            raise ValueError(f"low ({self.low}) must not exceed high ({self.high})")
        return self

    _END_SCHEMA: ClassVar[dict[str, Any]] = {"type": "number"}

    @classmethod
    def __get_pydantic_json_schema__(cls, schema: cs.CoreSchema, handler: GetJsonSchemaHandler) -> JsonSchemaValue:
        # The YAML forms `[low, high]` and a bare number are accepted too; say so, or editors flag `[0.5, 1.5]`.
        mapping = handler.resolve_ref_schema(handler(schema))
        end = cls._END_SCHEMA
        return {
            "anyOf": [
                {"type": "array", "items": end, "minItems": 2, "maxItems": 2},
                end,
                mapping,
            ],
            "description": cls.__doc__.strip().splitlines()[0] if cls.__doc__ else "",
        }


class AngleRange(Range):
    """An interval of angles ``[low, high]``; each end accepts units (``-45deg``)."""

    low: Angle
    high: Angle
    _END_SCHEMA: ClassVar[dict[str, Any]] = _ANGLE_SCHEMA
