"""The one safety net for live parameter changes, shared by the simulator, controller and
observer nodes: nothing raised while a change is checked or applied can kill a node.

``LiveParameters(node, check, apply)`` registers the node's two parameter callbacks:

* on set (before rclpy stores anything): the run rows' own checks
  (:func:`drill_twin.ros.params.check_run_changes`), then ``check(params)``, which validates
  the whole change (the node's case, the plant's :meth:`~drill_twin.physics.Plant.check_case`
  with the memory budget, the law's gains, ...) and returns what ``apply`` needs. A
  ``ValueError`` (CaseError, DtError, MemoryBudgetError, ParamError) rejects the change with
  its message; any other exception (an OverflowError, a MemoryError, a bug) rejects it too,
  named with its type. The reason is always one non-empty line.
* after set: ``apply(staged, params)`` with what ``check`` returned. Should it raise anyway,
  the parameters are set back to their previous values (an ordinary parameter event, so
  every reader sees the revert), the error is logged, and the run carries on as it was.
"""

from __future__ import annotations

from typing import Any, Callable, Iterable

from rcl_interfaces.msg import SetParametersResult

from drill_twin.ros.params import check_run_changes

REASON_CHARS = 500        # a rejection reason is one line of at most this many characters


def one_line(text: Any, fallback: str = "rejected", limit: int = REASON_CHARS) -> str:
    """``text`` as one non-empty line of at most ``limit`` characters."""
    line = " ".join(str(text).split()) or fallback
    return line if len(line) <= limit else line[:limit - 3] + "..."


def reason_of(exc: BaseException, names: Iterable[str] = ()) -> str:
    """The rejection reason for an exception raised while checking a change: a ValueError's
    own message; anything else also says what it was and what it was about."""
    if isinstance(exc, ValueError):
        return one_line(exc, type(exc).__name__)
    about = ", ".join(names) or "the change"
    return one_line(f"{about} could not be checked ({type(exc).__name__}: {exc}); "
                    f"nothing was changed")


def _names(params) -> list[str]:
    return [str(getattr(p, "name", p)) for p in params]


class LiveParameters:
    """The guarded on-set and post-set callbacks of one node (see the module docstring).

    ``check(params) -> staged`` raises to reject; ``apply(staged, params)`` applies (it
    should not fail: all that can fail belongs in ``check``). Counts, for tests and logs:
    ``rejected`` changes and ``reverted`` ones (``apply`` raised).
    """

    def __init__(self, node, check: Callable[[list], Any],
                 apply: Callable[[Any, list], None]):
        self.node, self._check, self._apply = node, check, apply
        self._staged: Any = None
        self._previous: list = []
        self._reverting = False
        self.rejected = self.reverted = 0
        node.add_on_set_parameters_callback(self.on_set)
        node.add_post_set_parameters_callback(self.post_set)

    # --- on set: validate everything, store nothing ---
    def on_set(self, params) -> SetParametersResult:
        self._staged, self._previous = None, []
        if self._reverting:
            return SetParametersResult(successful=True)
        try:
            reason = check_run_changes(params)
            if not reason:
                self._staged = self._check(list(params))
                self._previous = self._current(params)
        except Exception as exc:  # noqa: BLE001 -- the safety net: a rejection, never a crash
            reason = reason_of(exc, _names(params))
        if reason:
            self._staged = None
            self.rejected += 1
            reason = one_line(reason)
            self._log("warning", f"parameter change rejected: {reason}")
            return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _current(self, params) -> list:
        """The values the change replaces (to set them back should ``apply`` fail)."""
        old = []
        for p in params:
            try:
                old.append(self.node.get_parameter(p.name))
            except Exception:  # noqa: BLE001 -- declared but unset (an empty array key)
                pass
        return old

    # --- after set: apply what was checked ---
    def post_set(self, params) -> None:
        if self._reverting:
            return
        staged, previous = self._staged, self._previous
        self._staged, self._previous = None, []
        try:
            self._apply(staged, list(params))
        except Exception as exc:  # noqa: BLE001 -- the safety net: revert, never a crash
            self.reverted += 1
            self._log("error", f"parameter change to {', '.join(_names(params))} failed "
                               f"while applying it and was reverted: "
                               f"{one_line(f'{type(exc).__name__}: {exc}')}")
            self._revert(previous)

    def _revert(self, previous: list) -> None:
        if not previous:
            return
        self._reverting = True
        try:
            self.node.set_parameters(previous)
        except Exception as exc:  # noqa: BLE001
            self._log("error", f"could not set the parameters back: {one_line(exc)}")
        finally:
            self._reverting = False

    def _log(self, level: str, text: str) -> None:
        try:
            getattr(self.node.get_logger(), level)(text)
        except Exception:  # noqa: BLE001 -- a log line must not turn into a crash
            pass
