"""Shared parameter checks (one home for each rule), in the spirit of scikit-learn's
parameter validation: NumPy scalars are accepted wherever a Python int or float is, bools
are not numbers, and a failure raises `InvalidInputError` naming the parameter, the value
and what was expected."""

import math
import numbers
from collections.abc import Iterable

from diva.errors import InvalidInputError


def check_int(name: str, value, minimum: int = 1, maximum: int | None = None) -> int:
    """`value` as an int, if it is an integer in [minimum, maximum]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum \
            or (maximum is not None and value > maximum):
        bound = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
        raise InvalidInputError(f"{name} must be an integer {bound}, got {value!r}")
    return int(value)


def check_real(name: str, value, low: float = -math.inf, high: float = math.inf,
               low_open: bool = False, high_open: bool = False) -> float:
    """`value` as a float, if it is a finite real number within the interval."""
    ok = (not isinstance(value, bool) and isinstance(value, numbers.Real)
          and math.isfinite(value)
          and (value > low if low_open else value >= low)
          and (value < high if high_open else value <= high))
    if not ok:
        if math.isinf(high) and not math.isinf(low):
            where = f"{'>' if low_open else '>='} {low:g}"
        else:
            left, right = "(" if low_open else "[", ")" if high_open else "]"
            where = f"in {left}{low:g}, {high:g}{right}"
        raise InvalidInputError(f"{name} must be a finite number {where}, got {value!r}")
    return float(value)


def check_kappa(value) -> float:
    """κ, the closeness of model-free pairs: a fraction of the state diameter in (0, 1]."""
    return check_real("kappa", value, 0.0, 1.0, low_open=True)


def check_choice(name: str, value, choices: Iterable):
    """`value`, if it is one of `choices`."""
    choices = tuple(choices)
    if value not in choices:
        raise InvalidInputError(f"{name} must be one of {choices}, got {value!r}")
    return value
