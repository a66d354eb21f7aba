"""Where a model keeps the state every model has, in its own state vector.

The models order their state vectors differently (the lumped model keeps a twist, the D-L
model a ring-buffer head), so each model module exposes its :class:`StateLayout` as
``LAYOUT``; :class:`~drill_twin.physics.Plant` resolves it once per run and a compiled loop
reads the positions from :meth:`StateLayout.as_array` with the ``IX_*`` indices.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

# positions in StateLayout (and in its as_array())
IX_W_RT, IX_W_B, IX_TH_RT, IX_TH_B, IX_STUCK = range(5)


class StateLayout(NamedTuple):
    """Indices into a model's state vector of the quantities every model has."""

    table_speed_rad_s: int
    bit_speed_rad_s: int
    table_angle_rad: int
    bit_angle_rad: int
    bit_stuck: int

    def as_array(self) -> np.ndarray:
        """The indices as an int64 array (order ``IX_*``), for compiled code."""
        return np.array(self, dtype=np.int64)
