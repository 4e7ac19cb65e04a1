"""Node outputs as plain JSON (``mcflow export``)."""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction
from typing import Any


def to_jsonable(value: Any) -> Any:
    """Convert a node output to JSON types: arrays become nested lists, dataclasses dicts.

    A value with a ``to_json()`` method decides its own form.  Non-finite
    floats become ``None`` (JSON has no NaN).
    """
    if hasattr(value, "to_json") and callable(value.to_json):
        return to_jsonable(value.to_json())
    if value is None or isinstance(value, (bool, str, int)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Fraction):
        return f"{value.numerator}/{value.denominator}"
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)
                if not f.name.startswith("_")}
    if type(value).__module__ == "numpy":
        return to_jsonable(value.tolist())
    return str(value)
