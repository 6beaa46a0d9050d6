"""Input checks shared by the configs, the obstacles and the environment.

Every check names the field and says what is allowed, in the form
``"<field>: <what is allowed>, got <value>"``, and raises ``err``
(``ValueError`` unless the caller passes a subclass such as
:class:`~wpg_gym.config.ConfigError`). Booleans are never numbers here
(``True`` is refused where a number is expected, and 1 or "yes" where a
boolean is), and neither are strings or complex numbers.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from typing import Any

import numpy as np

__all__ = ["got", "is_real", "number", "integer", "flag", "choice", "pair", "is_flat", "real_vector", "bounds"]


def got(v: Any) -> str:
    """The ``got …`` part of a message: the value's repr (shortened), with its type for a NumPy scalar."""
    text = repr(v)
    if len(text) > 80:
        text = text[:77] + "..."
    if isinstance(v, np.generic) and not text.startswith("np."):  # NumPy < 2 prints 1.0 for np.float32(1.0)
        text = f"{type(v).__name__}({text})"
    return text


def is_real(v: Any) -> bool:
    """A real number: int, float or a NumPy integer/float scalar, but not a bool."""
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


def _shown(x: float, *near: float) -> str:
    """x as %g, or in full where %g would print it as one of ``near`` (2.5000000000000004 is not 2.5)."""
    text = f"{x:g}"
    return repr(x) if any(text == f"{y:g}" and x != y for y in near) else text


def _interval(lo: float, hi: float, lo_open: bool) -> str:
    if hi == math.inf:
        return f"{'>' if lo_open else '>='} {lo:g}"
    if lo == -math.inf:
        return f"<= {hi:g}"
    return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}]"


def number(
    field: str,
    v: Any,
    lo: float = -math.inf,
    hi: float = math.inf,
    *,
    lo_open: bool = False,
    err: type = ValueError,
    why: str = "",
) -> float:
    """A finite real number in [lo, hi] ((lo, hi] if ``lo_open``); ``why``, the reason for the bounds,
    is added to the message."""
    if not is_real(v):
        raise err(f"{field}: expected a number, got {got(v)}")
    try:
        x = float(v)
    except OverflowError:  # an int beyond float range
        x = math.inf if v > 0 else -math.inf
    if not math.isfinite(x):
        raise err(f"{field}: must be finite (not NaN or inf), got {x}")
    if not (lo < x if lo_open else lo <= x) or x > hi:
        raise err(f"{field}: must be {_interval(lo, hi, lo_open)}{why}, got {_shown(x, lo, hi)}")
    return x


def integer(field: str, v: Any, lo: int, hi: int | None = None, *, err: type = ValueError) -> int:
    """A whole number in [lo, hi]; an integral float (16.0, as YAML may give) is taken as an int."""
    if isinstance(v, (float, np.floating)) and float(v).is_integer():
        v = int(v)
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise err(f"{field}: expected an integer, got {got(v)}")
    if v < lo or (hi is not None and v > hi):
        rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise err(f"{field}: must be an integer {rng}, got {v}")
    return int(v)


def flag(field: str, v: Any, *, err: type = ValueError) -> bool:
    """A real boolean (True/False), not 1, 0 or "yes"."""
    if not isinstance(v, (bool, np.bool_)):
        raise err(f"{field}: expected true or false, got {got(v)}")
    return bool(v)


def choice(field: str, v: Any, options: Iterable[str], *, err: type = ValueError) -> str:
    """One of the strings ``options``."""
    options = list(options)
    if not (isinstance(v, str) and v in options):
        raise err(f"{field}: must be one of {options}, got {got(v)}")
    return v


def is_flat(v: Any) -> bool:
    """A list, tuple or 1-D array (not a string, a mapping or a scalar)."""
    return isinstance(v, (list, tuple)) or (isinstance(v, np.ndarray) and v.ndim == 1)


def real_vector(field: str, v: Any, n: int, what: str, *, err: type = ValueError) -> np.ndarray:
    """n finite real numbers (a list, tuple or 1-D array) as a float array; ``what`` describes them.

    An entry that is not a finite number is named by its index (``field[1]``)."""
    if not (is_flat(v) and len(v) == n):
        raise err(f"{field}: expected {what}, got {got(v)}")
    return np.array([number(f"{field}[{i}]", x, err=err) for i, x in enumerate(v)])


def pair(field: str, v: Any, *, err: type = ValueError) -> tuple[float, float]:
    """Two finite real numbers [x, y] (a list, tuple or array of length 2)."""
    a = real_vector(field, v, 2, "a pair [x, y] of numbers", err=err)
    return float(a[0]), float(a[1])


def bounds(
    field: str, v: Any, lo: float, hi: float, *, whole: bool = False, err: type = ValueError, why: str = ""
) -> tuple[float, float] | tuple[int, int]:
    """A range [min, max] with lo <= min <= max <= hi; whole numbers if ``whole``."""
    what = f"[min, max] with {lo:g} <= min <= max <= {hi:g}{' (whole numbers)' if whole else ''}{why}"
    if not is_flat(v) or len(v) != 2:
        raise err(f"{field}: expected {what}, got {got(v)}")

    def entry(i: int) -> float:
        if whole:
            return integer(f"{field}[{i}]", v[i], int(lo), int(hi), err=err)
        return number(f"{field}[{i}]", v[i], lo, hi, err=err, why=why)

    a, b = entry(0), entry(1)
    if a > b:
        raise err(f"{field}: expected {what}, got min {_shown(a, b)} > max {_shown(b, a)}")
    return a, b
