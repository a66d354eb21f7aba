"""The bottom-hole surface of the multi_section model's axial side (compiled).

As in the lumped axial model (docs/model.md, Axial-torsional lumped model): node j
(unwrapped bit angle j dth, dth = (2 pi / N) / SURFACE_NODES) holds the depth the blade left
there, kept over one blade passage of angle (a ring of ``SURFACE_NODES + 4`` values, so a
long stick adds nothing).
The blade at theta sees the previous blade's surface S(theta - 2 pi / N), linear between nodes;
a bit turned back sees the surface it has just cut. The ring lives at the end of the state
vector (node j in ``x[SURF + j % (SURFACE_NODES + 4)]``: one contiguous block, cheap to
index, and the wave history keeps its small rows).
"""

from __future__ import annotations

import math

from drill_twin.compiled import njit
from drill_twin.physics.models.multi_section_axial_lines import (AX_NB, AX_NODES, AX_SURF,
                                                                 AX_SURF_R, S_N_MAX, S_S_MAX,
                                                                 S_TH_MAX)


@njit
def _node(p, q, x, j):
    return x[int(p[q + AX_SURF]) + j % int(p[q + AX_SURF_R])]


@njit
def _set_node(p, q, x, j, value):
    x[int(p[q + AX_SURF]) + j % int(p[q + AX_SURF_R])] = value


@njit
def _dth(p, q):
    return 2.0 * math.pi / p[q + AX_NB] / p[q + AX_NODES]


@njit
def previous_pass(p, q, x, theta):
    """S(theta - 2 pi / N): the surface the previous blade left."""
    f = theta / _dth(p, q) - p[q + AX_NODES]
    j = math.floor(f)
    f -= j
    j = int(j)
    return (1.0 - f) * _node(p, q, x, j) + f * _node(p, q, x, j + 1)


@njit
def _this_pass(p, q, x, xa, hist, theta):
    """The surface this blade left at ``theta`` (behind the furthest angle reached)."""
    dth = _dth(p, q)
    n_max = int(x[xa + S_N_MAX])
    f = theta / dth
    j = int(math.floor(f))
    j = max(j, n_max - int(p[q + AX_NODES]))
    if j >= n_max:
        a0 = n_max * dth
        th_max = x[xa + S_TH_MAX]
        g = (theta - a0) / (th_max - a0) if th_max > a0 else 0.0
        return (1.0 - g) * _node(p, q, x, n_max) + g * x[xa + S_S_MAX]
    g = min(max(f - j, 0.0), 1.0)
    return (1.0 - g) * _node(p, q, x, j) + g * _node(p, q, x, j + 1)


@njit
def depth_of_cut(p, q, x, xa, hist, theta, u):
    """N (U - S) [m per revolution] at bit angle ``theta`` and depth ``u`` (< 0: off)."""
    if theta >= x[xa + S_TH_MAX]:
        s = previous_pass(p, q, x, theta)
    else:
        s = _this_pass(p, q, x, xa, hist, theta)
    return p[q + AX_NB] * (u - s)


@njit
def write_surface(p, q, x, xa, hist, th0, th1, u0, u1):
    """Record the surface the bit leaves while turning beyond the furthest angle, the depth
    linear in the angle over the step (never above the previous pass: no re-filling)."""
    if th1 <= x[xa + S_TH_MAX]:
        return
    dth = _dth(p, q)
    j = int(x[xa + S_N_MAX]) + 1
    back = int(p[q + AX_NODES])
    while j * dth <= th1:
        f = (j * dth - th0) / (th1 - th0) if th1 > th0 else 1.0
        _set_node(p, q, x, j, max(u0 + (u1 - u0) * f, _node(p, q, x, j - back)))
        x[xa + S_N_MAX] = j
        j += 1
    x[xa + S_S_MAX] = max(u1, previous_pass(p, q, x, th1))
    x[xa + S_TH_MAX] = th1
