"""The row type of the case schema: one case key, its type, unit, range and default.

It imports nothing, so that every module that declares case keys can use it: the schema's
own tables (:mod:`drill_twin.case.schema`) and each bit-rock law's ``CASE_KEYS``
(:mod:`drill_twin.physics.laws`), which the schema adds to its own.
"""

from dataclasses import dataclass

REQUIRED = object()   # marks a key that every case file must give


@dataclass(frozen=True)
class Key:
    """One case parameter.

    ``minimum``/``maximum`` bound the value (for a string key: its length); ``exclusive_min``
    makes the minimum strict. ``why`` says where the bounds come from. ``array`` makes the
    value a ROS 2 array of ``kind`` (double or string array; the bounds hold for each
    element; an empty array is the default). A key with a ``default`` is optional: a file
    without it gets the default (``()`` for an array: :mod:`drill_twin.case.string` says what
    that means).
    """

    name: str
    kind: type
    unit: str
    description: str
    minimum: float | None = None
    maximum: float | None = None
    exclusive_min: bool = False
    why: str = ""
    array: bool = False
    default: object = REQUIRED
    zero_allowed: bool = False     # 0 is also allowed (an override key: 0 = from geometry)

    @property
    def optional(self) -> bool:
        return self.default is not REQUIRED


def option(name, unit, description, lo, hi, why, default, kind=float, array=False,
           exclusive_min=False) -> Key:
    """An optional key: a file without it gets ``default``."""
    return Key(name, kind, unit, description, minimum=lo, maximum=hi, why=why, array=array,
               default=default, exclusive_min=exclusive_min)
