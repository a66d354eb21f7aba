"""Bit-rock laws: the friction between bit and rock, as selectable submodels.

A case chooses its law with the key ``bit_rock_law`` (default ``stribeck``, the paper's);
every model's kernel calls the chosen law's compiled functions through the one compiled
dispatch below (an integer law id in the model's parameter vector), never a copy of them.

To implement a new law, write one module that provides (:mod:`~.stribeck` is the example of
the functions, :mod:`~.rgd` of a law with case keys of its own):

* ``NAME``: the value of ``bit_rock_law`` that selects it;
* ``CASE_KEYS``: the law's own case keys, a tuple of :class:`drill_twin.case.key.Key` rows
  (name with its unit, unit, description, range and why, and a default:
  ``drill_twin.case.key.option(...)``), empty if it reads only keys of the schema
  (:mod:`drill_twin.case.schema`). They become keys of every case file, checked, loaded,
  written and declared as ROS parameters like the schema's own (the schema asks the registry:
  :func:`drill_twin.case.schema.case_keys`), and ``case.<key>`` reads them. Each needs a
  default, so that every other case file loads unchanged; a name of the schema's own or one
  that another law declares otherwise is refused;
* optionally ``LIVE_KEYS``: the names of the keys it reads (its own or the schema's) that a
  running simulation may change (its own among them become scenario quantities:
  :func:`drill_twin.case.schema.live_keys`);
* ``N_PARAMS`` and ``parameters(case, layout) -> ndarray``: its parameters, packed into the model's
  parameter vector after the law block's two common slots (``p[o] = law id``,
  ``p[o + 1] =`` where the law's own state starts in the model's state vector);
* ``N_STATE``: how many state slots it keeps in the model's state vector (say a depth-of-cut
  history; 0 for a memoryless law);
* ``steepest_slope_nm_s_rad(case)``: the steepest negative slope of its torque against bit
  speed (the dt limit counts it as a negative damper on the bit);
* ``steady_torque_nm(case, speed_rad_s)``: its torque for a bit sliding steadily;
* compiled (``drill_twin.compiled.njit``), each taking the parameter vector ``p``, the law
  block's offset ``o`` and the model's state vector ``x`` first:
  ``torque(p, o, x, w)`` (friction magnitude sliding at ``w``),
  ``slip_direction(p, o, x, stuck, w, applied_nm, held_nm)`` (0 stuck, +1/-1 sliding, at a
  step's start; ``held_nm``: static torque the model adds, say wall friction),
  ``sticks(p, o, x, direction, new_w, applied_at_rest_nm, held_nm)`` (at a step's end) and
  ``advance(p, o, x, w, dt_s)`` (its own state after a step);

optionally ``normal_torque_slots(case)``: (slots of its block, coefficients) of the parameters
that are a coefficient times the bit's normal torque ``R_b W_ob`` (a run driven by a measured
weight on bit sets them step by step: :mod:`drill_twin.calibration.predict`);
optionally ``sliding_fit(speed, torque, normal_nm, mu_static, grid)``, its equation-error fit
for a calibration's start (:mod:`drill_twin.calibration.initial`), and add it to
:data:`LAWS` (one line), or call :func:`register_law` before the first run of a
process (and before loading a case that sets its keys). Nothing else changes: no row in
the case schema, no field of :class:`~drill_twin.case.Case`. A law that needs more of the
bit than its speed (its axial state, say) reads it from ``x`` through the model's
:class:`~drill_twin.physics.models.contract.StateLayout`, which the model hands to
:func:`law_block`.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from drill_twin.case.key import Key
from drill_twin.compiled import any_compiled, stop_disk_cache
from drill_twin.physics.laws import rgd, stribeck
from drill_twin.physics.registry_dispatch import compiled_dispatch

LAWS: dict[str, ModuleType] = {stribeck.NAME: stribeck,     # the registry, id = order
                               rgd.NAME: rgd}
DEFAULT_LAW = stribeck.NAME
LAW_SLOTS = 2               # every law block starts with (law id, state offset in x)
PROVIDES = ("NAME", "CASE_KEYS", "N_PARAMS", "N_STATE", "parameters",
            "steepest_slope_nm_s_rad", "steady_torque_nm", "torque", "slip_direction",
            "sticks", "advance")


def declared_case_keys() -> tuple[Key, ...]:
    """The case keys the registered laws declare (their ``CASE_KEYS``), in registry order,
    each once: the rows :func:`drill_twin.case.schema.case_keys` adds to the schema's own.
    The same tuple while the registry holds the same laws (the loader asks at every check)."""
    global _declared
    laws = tuple(LAWS.values())
    if _declared[0] != laws:
        keys: dict[str, Key] = {}
        for law in laws:
            for key in law.CASE_KEYS:
                keys.setdefault(key.name, key)
        _declared = (laws, tuple(keys.values()))
    return _declared[1]


_declared: tuple = ((), ())            # (the laws, their keys) of the last call


def declared_live_keys() -> tuple[str, ...]:
    """The laws' own case keys that their ``LIVE_KEYS`` name (a running simulation, a
    scenario's event, may change them), in registry order."""
    own = {key.name for key in declared_case_keys()}
    names = (n for law in LAWS.values() for n in getattr(law, "LIVE_KEYS", ()) if n in own)
    return tuple(dict.fromkeys(names))


def _check_case_keys(module: ModuleType) -> None:
    """A law's ``CASE_KEYS`` are Key rows, each with a default, none declared otherwise by
    another registered law (ValueError naming the law and the key)."""
    others = {k.name: k for law in LAWS.values() if law is not module for k in law.CASE_KEYS}
    for key in module.CASE_KEYS:
        if not isinstance(key, Key):
            raise ValueError(f"law {module.NAME}: CASE_KEYS holds {key!r}, not a "
                             "drill_twin.case.key.Key row")
        if not key.optional:
            raise ValueError(f"law {module.NAME}: case key {key.name!r} needs a default, so "
                             "that every case file without it still loads")
        if key.name in others and others[key.name] != key:
            raise ValueError(f"law {module.NAME}: case key {key.name!r} is another law's, "
                             "declared otherwise there")


def law_names() -> tuple[str, ...]:
    return tuple(LAWS)


def law_of(case) -> ModuleType:
    """The law module ``case.bit_rock_law`` names; ValueError naming the laws otherwise."""
    name = getattr(case, "bit_rock_law", DEFAULT_LAW)
    if name not in LAWS:
        raise ValueError(f"bit_rock_law must be one of {', '.join(LAWS)}, got {name!r}")
    return LAWS[name]


def law_id(case) -> int:
    return list(LAWS).index(law_of(case).NAME)


def block_size(case) -> int:
    """Slots of ``case``'s law block in a parameter vector."""
    return LAW_SLOTS + law_of(case).N_PARAMS


def law_block(case, state_offset: int, layout) -> np.ndarray:
    """The law block of a model's parameter vector: (law id, state offset, parameters).
    ``layout``: the model's StateLayout, for a law that reads more of the bit's state."""
    law = law_of(case)
    params = np.asarray(law.parameters(case, layout), dtype=np.float64)
    if params.shape != (law.N_PARAMS,):
        raise ValueError(f"law {law.NAME}: parameters() gave {params.shape}, "
                         f"N_PARAMS is {law.N_PARAMS}")
    return np.concatenate([[float(law_id(case)), float(state_offset)], params])


def state_size(case) -> int:
    return int(law_of(case).N_STATE)


def steepest_slope_nm_s_rad(case) -> float:
    return float(law_of(case).steepest_slope_nm_s_rad(case))


def steady_torque_nm(case, speed_rad_s: float) -> float:
    return float(law_of(case).steady_torque_nm(case, speed_rad_s))


# the compiled dispatch: name -> its arguments after the law id, and its value for an id
# outside the registry
DISPATCHED = {"torque": (("p", "o", "x", "w"), "math.nan"),
              "slip_direction": (("p", "o", "x", "stuck", "w", "applied", "held"), "math.nan"),
              "sticks": (("p", "o", "x", "d", "w", "applied", "held"), "False"),
              "advance": (("p", "o", "x", "w", "dt_s"), "None")}


def _dispatch(laws: list) -> dict:
    return {name: compiled_dispatch(name, args, [getattr(m, name) for m in laws], default)
            for name, (args, default) in DISPATCHED.items()}


def _build() -> None:
    """(Re)generate the compiled dispatch from :data:`LAWS` (module attributes)."""
    globals().update(_dispatch(list(LAWS.values())))
    _SINGLE.clear()


_SINGLE: dict[int, ModuleType] = {}


def single_law(law_index: int) -> ModuleType:
    """This package as the kernels see it when the law is known to be the ``law_index``-th
    of :data:`LAWS`: its compiled dispatch calls that law whatever id it is given. The
    model dispatch compiles each model's step once per law against it
    (:func:`~drill_twin.physics.registry_dispatch.specialised`)."""
    if law_index not in _SINGLE:
        view = ModuleType(f"{__name__}[{list(LAWS)[law_index]}]")
        view.__dict__.update({k: v for k, v in globals().items() if not k.startswith("__")})
        view.__dict__.update(_dispatch([list(LAWS.values())[law_index]]))
        _SINGLE[law_index] = view
    return _SINGLE[law_index]


def on_register(listener) -> None:
    """Call ``listener()`` after each :func:`register_law` (the model dispatch, which
    compiles each model's step once per law, rebuilds)."""
    _LISTENERS.append(listener)


def register_law(module: ModuleType) -> None:
    """Add a law module (providing :data:`PROVIDES`) to the registry.

    Call it before the first run of the process: the compiled kernels bind the dispatch when
    they first compile. From then on the law's ``CASE_KEYS`` are case keys (a case loaded
    before reads them as their defaults). The on-disk kernel cache cannot see a law from
    outside the package, so it is turned off for this process (every kernel compiles afresh,
    once).
    """
    missing = [name for name in PROVIDES if not hasattr(module, name)]
    if missing:
        raise ValueError(f"law module {module.__name__} does not provide {', '.join(missing)}")
    _check_case_keys(module)
    if any_compiled() or getattr(torque, "signatures", None):
        raise RuntimeError("register bit-rock laws before the first run of the process: the "
                           "compiled kernels already bound the law dispatch")
    LAWS[module.NAME] = module
    stop_disk_cache()
    _build()
    for listener in _LISTENERS:
        listener()


torque = slip_direction = sticks = advance = None
_LISTENERS: list = []      # called after a registration (on_register)
for _law in LAWS.values():
    _check_case_keys(_law)
_build()
__all__ = ["DEFAULT_LAW", "LAWS", "law_block", "law_names", "law_of", "register_law",
           "steady_torque_nm", "steepest_slope_nm_s_rad"]
