"""Compiled dispatch over a registry: one integer id selects one of several compiled
functions of the same signature, in a compiled ``if`` chain that Numba inlines.

The models (:mod:`drill_twin.physics.models`) and the bit-rock laws
(:mod:`drill_twin.physics.laws`) are registries; their compiled dispatch is generated from the
registry, so adding an entry is a registry line, never an edit of an ``if`` chain. The generated
function is compiled on its first use inside a caller; callers read it as a module attribute
(``dispatch.plant_step``), so they compile against the registry as it is then. The dispatch
is inlined into its caller at Numba's IR level, so an ``if`` chain costs no call.

:func:`specialised` makes a copy of a compiled function (and of the compiled functions it
calls) with some of its globals replaced: the model dispatch uses it to give each model one
step per bit-rock law, in which the law dispatch has a single entry, so that a run carries
no code of the laws it does not use (a second law's branch in every law call of a step cost
a lumped step about half its time).
"""

from __future__ import annotations

import math
import types

from drill_twin.compiled import HAVE_NUMBA


def compiled_dispatch(name: str, args: tuple[str, ...], functions: list, default: str = "None",
                      select=None):
    """``name(which, *args)``: ``functions[which](*args)``, compiled; ``default`` (the text
    of an expression) for an id outside the registry.

    ``select``: a compiled function of the arguments that gives the id instead (the
    function then takes ``name(*args)``); a single function without ``select`` ignores
    ``which`` (a dispatch already decided)."""
    head = ", ".join(args) if select is not None else f"which, {', '.join(args)}"
    lines = [f"def {name}({head}):"]
    scope = {"math": math, "select": select}
    if select is not None:
        lines.append(f"    which = select({', '.join(args)})")
    for i, fn in enumerate(functions):
        scope[f"f{i}"] = fn
        if len(functions) == 1 and select is None:
            lines.append(f"    return f{i}({', '.join(args)})")
        else:
            lines.append(f"    if which == {i}:\n        return f{i}({', '.join(args)})")
    lines.append(f"    return {default}")
    exec("\n".join(lines), scope)       # noqa: S102 - our own text, from the registry
    fn = scope[name]
    fn.__doc__ = f"Compiled dispatch over {len(functions)} entries (generated)."
    if not HAVE_NUMBA:
        return fn
    import numba

    # no on-disk cache of its own (it has no source file); its callers cache it inlined
    return numba.njit(cache=False, fastmath=False, inline="always")(fn)


def _names(code) -> set[str]:
    """The global names a code object (and the code nested in it) may read."""
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _names(const)
    return names


def specialised(fn, replace: dict, memo: dict):
    """A compiled copy of the compiled function ``fn`` in which each global that is (by
    identity) a key of ``replace`` is that key's value, and each compiled function it calls
    that needs such a replacement, itself or further down, is its specialised copy; ``fn``
    itself where nothing needs replacing. ``memo``: copies made so far for this ``replace``.

    A global reached as another module's attribute is not followed (the copy then calls the
    general function: correct, only not specialised). The copies have no on-disk cache of
    their own; the cached kernels that call them hold their code."""
    from numba.core.dispatcher import Dispatcher

    if id(fn) in memo:
        return memo[id(fn)]
    memo[id(fn)] = fn                   # a recursive call stays general
    py = fn.py_func
    subs = {}
    for name in _names(py.__code__):
        if name not in py.__globals__:
            continue
        value = py.__globals__[name]
        if id(value) in replace:
            subs[name] = replace[id(value)]
        elif isinstance(value, Dispatcher):
            copy = specialised(value, replace, memo)
            if copy is not value:
                subs[name] = copy
    if not subs:
        return fn
    clone = types.FunctionType(py.__code__, {**py.__globals__, **subs}, py.__name__,
                               py.__defaults__, py.__closure__)
    clone.__qualname__, clone.__doc__ = py.__qualname__, py.__doc__
    import numba

    options = {key: fn.targetoptions[key] for key in ("inline", "nogil")
               if key in fn.targetoptions}
    memo[id(fn)] = numba.njit(cache=False, fastmath=False, **options)(clone)
    return memo[id(fn)]
