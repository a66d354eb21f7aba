"""Parameter ranges for sweeps and maps: ``start:stop:step``, inclusive of ``stop``.

Levels are computed as ``start + i * step`` (never by repeated addition) and rounded to 12
significant digits, so that ``8000:14000:50`` gives exactly 8000, 8050, ..., 14000 and the
same text always gives the same levels (resume matches CSV rows to levels by value).
"""

from __future__ import annotations

import math

MAX_LEVELS = 1_000_000


class RangeError(ValueError):
    """A range text is malformed or inconsistent; the message says what to write."""


def _number(text: str, what: str, spec: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise RangeError(f"{what} in range {spec!r} is not a number: {text!r}") from None
    if not math.isfinite(value):
        raise RangeError(f"{what} in range {spec!r} must be finite, got {text!r}")
    return value


def _tidy(value: float) -> float:
    return float(f"{value:.12g}") + 0.0        # + 0.0 turns -0.0 into 0.0


def parse_range(spec: str, name: str = "range", unit: str = "") -> tuple[float, ...]:
    """Levels of ``"start:stop:step"`` (``stop`` included) or of a single number.

    Raises :class:`RangeError` unless ``start < stop``, ``step > 0`` and ``stop - start`` is a
    whole number of steps. ``name``/``unit`` only word the error messages.
    """
    label = f"{name} [{unit}]" if unit else name
    text = str(spec).strip()
    parts = text.split(":")
    if len(parts) == 1:
        return (_tidy(_number(parts[0], label, text)),)
    if len(parts) != 3:
        raise RangeError(f"{label}: expected START:STOP:STEP (e.g. 8000:14000:50), got {text!r}")
    start, stop, step = (_number(p, w, text) for p, w in zip(parts, ("START", "STOP", "STEP")))
    if step <= 0:
        raise RangeError(f"{label}: STEP must be > 0, got {step:g} in {text!r}")
    if not start < stop:
        raise RangeError(f"{label}: START must be below STOP, got {start:g} >= {stop:g} "
                         f"in {text!r}")
    steps = (stop - start) / step
    n = round(steps)
    if abs(steps - n) > 1e-9 * max(1.0, abs(steps)):
        raise RangeError(f"{label}: STOP - START = {stop - start:g} is not a whole number of "
                         f"STEP = {step:g} in {text!r}; STOP is included, so choose it on the grid")
    if n + 1 > MAX_LEVELS:
        raise RangeError(f"{label}: {n + 1} levels in {text!r} is more than {MAX_LEVELS}")
    return tuple(_tidy(start + i * step) for i in range(n + 1))


def level_key(value: float) -> str:
    """The text a level is written as in CSV files, and matched by on resume."""
    return f"{value:.12g}"
