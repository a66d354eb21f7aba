"""The one compiled dispatch over the models: :func:`plant_step` and :func:`plant_outputs`.

Generated from the registry (:data:`drill_twin.physics.models.MODELS`, whose order is the
model id): ``plant_step(model_id, x, hist, p, u, dt_s)`` calls that model's compiled step,
``plant_outputs(model_id, x, hist, p)`` its (surface torque, torque on bit). The live node's
:class:`~drill_twin.physics.plant.Plant`, ``simulate()``, the scenario run and the
prescribed-speed replay all step through them. Compiled loops read them as attributes of
this module, so a model registered before the first run is in the dispatch they compile.

A model that says where its law block is (its contract's ``law_offset``) steps through one
copy of its step per bit-rock law (:func:`~drill_twin.physics.laws.single_law`), chosen by
the law id in its parameter vector: the same code, with the law's calls going straight to
that law. A model that does not say steps through its own step and the general law dispatch.
"""

from __future__ import annotations

from drill_twin.compiled import HAVE_NUMBA, any_compiled, njit
import drill_twin.physics.laws as laws
import drill_twin.physics.models as models
from drill_twin.physics.registry_dispatch import compiled_dispatch, specialised

STEP_ARGS = ("x", "hist", "p", "u", "dt_s")

_step = _outputs = _extra = None       # the generated dispatch over the registry


@njit
def _no_extra(x, hist, p, out):
    """The extra outputs of a model that has none."""
    return None


@njit(inline=True)
def plant_step(model, x, hist, p, u, dt_s):
    """One step of model ``model`` (its id) from the state ``x``, ``hist`` in place."""
    _step(model, x, hist, p, u, dt_s)


@njit(inline=True)
def plant_outputs(model, x, hist, p):
    """(surface torque, torque on bit) [N m] of model ``model`` in the state ``x``, ``hist``."""
    return _outputs(model, x, hist, p)


@njit(inline=True)
def plant_extra(model, x, hist, p, out):
    """The outputs of model ``model`` beyond the two torques, into ``out``."""
    _extra(model, x, hist, p, out)


def _build(check_only: bool = False) -> None:
    global _step, _outputs, _extra
    if any_compiled():
        raise RuntimeError("register models before the first run of the process: the "
                           "compiled loops already bound the model dispatch")
    if check_only:
        return
    entries = list(models.MODELS.values())
    memos = [{} for _ in laws.LAWS]
    _step = compiled_dispatch("plant_step", STEP_ARGS, [_law_steps(m, memos) for m in entries])
    _outputs = compiled_dispatch("plant_outputs", ("x", "hist", "p"),
                                 [m.outputs for m in entries], "(math.nan, math.nan)")
    _extra = compiled_dispatch("plant_extra", ("x", "hist", "p", "out"),
                               [m.extra_outputs_fn or _no_extra for m in entries])


def _law_steps(model, memos: list):
    """``model``'s step, as one copy per bit-rock law behind a dispatch on the law id in
    ``p`` (the law's slot ``p[model.law_offset(p)]``); the step itself for a model whose
    law block is not declared, or without Numba. ``memos``: one per law, the copies made so
    far (a helper two models share is copied once)."""
    if model.law_offset is None or not HAVE_NUMBA:
        return model.step
    import numba

    offset = numba.njit(inline="always")(getattr(model.law_offset, "py_func",
                                                 model.law_offset))

    def law_of(x, hist, p, u, dt_s):
        return int(p[offset(p)])

    copies = [specialised(model.step, {id(laws): laws.single_law(i)}, memos[i])
              for i in range(len(laws.LAWS))]
    return compiled_dispatch(f"{model.name}_step", STEP_ARGS, copies,
                             select=numba.njit(inline="always")(law_of))


@njit
def plant_steps(model, x, hist, p, u, dt_s, n_steps):
    """``n_steps`` of :func:`plant_step` with the drive inputs ``u`` held, in one call."""
    for _ in range(n_steps):
        plant_step(model, x, hist, p, u, dt_s)


@njit
def plant_row(model, x, hist, p, at):
    """The state values at the four indices ``at`` and :func:`plant_outputs`, in one call:
    ``(x[at[0]], ..., x[at[3]], surface torque, torque on bit)`` (the live node's state)."""
    surface, bit = plant_outputs(model, x, hist, p)
    return x[at[0]], x[at[1]], x[at[2]], x[at[3]], surface, bit


_build()
models.on_register(_build)
laws.on_register(_build)
