"""Checks at the boundary: every public constructor validates its inputs here.

Each function returns the cleaned value or raises :class:`InputError` naming the
parameter, the value and what would be valid.
"""
from __future__ import annotations

import math
import numbers

import numpy as np

from .errors import InputError


def real(name: str, value, *, low=None, high=None, low_open=False, high_open=False) -> float:
    """A finite real number inside optional bounds."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(name, value, "a real number")
    value = float(value)
    if not math.isfinite(value):
        raise InputError(name, value, "a finite real number")
    if low is not None and (value < low or (low_open and value == low)):
        raise InputError(name, value, f"a number {'>' if low_open else '>='} {low:g}")
    if high is not None and (value > high or (high_open and value == high)):
        raise InputError(name, value, f"a number {'<' if high_open else '<='} {high:g}")
    return value


#: The range of a positive scale (a length, a stiffness, a step): the product of two stays finite
#: and nonzero in double precision, so no force or energy built from them overflows.
SCALE_RANGE = (1e-150, 1e150)


def positive(name: str, value) -> float:
    """A finite real number > 0, within :data:`SCALE_RANGE`."""
    value = real(name, value, low=0.0, low_open=True)
    if not SCALE_RANGE[0] <= value <= SCALE_RANGE[1]:
        raise InputError(name, value, f"a number > 0 between {SCALE_RANGE[0]:g} and {SCALE_RANGE[1]:g} (products of "
                         "such scales must stay finite in double precision): a value in a sensible unit")
    return value


def integer(name: str, value, *, low=None, high=None) -> int:
    """An integer inside optional bounds (a float with an integral value is refused)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InputError(name, value, "an integer" + (f" >= {low}" if low is not None else ""))
    value = int(value)
    if low is not None and value < low:
        raise InputError(name, value, f"an integer >= {low}")
    if high is not None and value > high:
        raise InputError(name, value, f"an integer <= {high}")
    return value


def boolean(name: str, value) -> bool:
    """True or False (not 0/1, not a string)."""
    if not isinstance(value, bool):
        raise InputError(name, value, "True or False")
    return value


def finite_array(name: str, value, *, shape=None, ndim=None) -> np.ndarray:
    """A float array with only finite entries and, optionally, a given shape."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, value, "an array of real numbers") from None
    if ndim is not None and arr.ndim != ndim:
        raise InputError(name, f"array of shape {arr.shape}", f"an array with {ndim} dimensions")
    if shape is not None and any(s is not None and s != a for s, a in zip(shape, arr.shape)):
        raise InputError(name, f"array of shape {arr.shape}", f"shape {shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise InputError(name, f"non-finite entry at index {tuple(int(i) for i in bad)}",
                         "finite values only")
    return arr


def one_of(name: str, value, *, options) -> str:
    """One of a few named choices (strings)."""
    if not isinstance(value, str) or value not in options:
        raise InputError(name, value, "one of " + ", ".join(options))
    return value


def _bounds(kwargs) -> str:
    parts = []
    if kwargs.get("low") is not None:
        parts.append(f"{'>' if kwargs.get('low_open') else '>='} {kwargs['low']:g}")
    if kwargs.get("high") is not None:
        parts.append(f"{'<' if kwargs.get('high_open') else '<='} {kwargs['high']:g}")
    return (" " + " and ".join(parts)) if parts else ""


def expected(check, **kwargs) -> str:
    """What ``check`` with these options accepts, in words (the text of its error message)."""
    if check is real:
        return "a real number" + _bounds(kwargs)
    if check is positive:
        return "a real number > 0"
    if check is integer:
        return "an integer" + _bounds(kwargs)
    if check is boolean:
        return "True or False"
    if check is one_of:
        return "one of " + ", ".join(kwargs["options"])
    return check.__doc__.strip().splitlines()[0] if check.__doc__ else check.__name__


def attrs_validator(check, **kwargs):
    """Wrap one of the checks above as an attrs field validator; its ``expected`` attribute says
    what it accepts (for listings of parameters)."""

    def _validate(instance, attribute, value):
        check(attribute.name, value, **kwargs)

    _validate.expected = expected(check, **kwargs)
    return _validate
