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

plant_step = plant_outputs = plant_extra = None


@njit
def _no_extra(x, hist, p, out):
    """The extra outputs of a model that has none."""
    return None


def _build(check_only: bool = False) -> None:
    global plant_step, plant_outputs, plant_extra
    if any_compiled() or getattr(plant_step, "signatures", None):
        raise RuntimeError("register models before the first run of the process: the "
                           "compiled loops already bound the model dispatch")
    if check_only:
        return
    entries = list(models.MODELS.values())
    plant_step = compiled_dispatch("plant_step", STEP_ARGS, [_law_steps(m) for m in entries])
    plant_outputs = compiled_dispatch("plant_outputs", ("x", "hist", "p"),
                                      [m.outputs for m in entries], "(math.nan, math.nan)")
    # plant_extra(model_id, x, hist, p, out): the model's outputs beyond the two torques
    plant_extra = compiled_dispatch("plant_extra", ("x", "hist", "p", "out"),
                                    [m.extra_outputs_fn or _no_extra for m in entries])


def _law_steps(model):
    """``model``'s step, as one copy per bit-rock law behind a dispatch on the law id in
    ``p`` (the law's slot ``p[model.law_offset(p)]``); the step itself for a model whose
    law block is not declared, or without Numba."""
    if model.law_offset is None or not HAVE_NUMBA:
        return model.step
    import numba

    offset = numba.njit(inline="always")(model.law_offset)

    def law_of(x, hist, p, u, dt_s):
        return int(p[offset(p)])

    copies = [specialised(model.step, {id(laws): laws.single_law(i)}, {})
              for i in range(len(laws.LAWS))]
    return compiled_dispatch(f"{model.name}_step", STEP_ARGS, copies,
                             select=numba.njit(inline="always")(law_of))


@njit
def plant_steps(model, x, hist, p, u, dt_s, n_steps):
    """``n_steps`` of :func:`plant_step` with the drive inputs ``u`` held, in one call."""
    for _ in range(n_steps):
        plant_step(model, x, hist, p, u, dt_s)


_build()
models.on_register(_build)
laws._LISTENERS.append(_build)
