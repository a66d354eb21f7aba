"""Process checks shared by the signal tests: a process's children and waiting for an exit."""

from __future__ import annotations

import os
import select


def child_pids(pid: int) -> list:
    """The pids of ``pid``'s children ([] if it is gone)."""
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(p) for p in f.read().split()]
    except OSError:
        return []


def exited(pid: int, timeout_s: float) -> bool:
    """Wait for ``pid`` to end: a pidfd becomes readable when the process terminates."""
    try:
        fd = os.pidfd_open(pid)
    except ProcessLookupError:
        return True
    try:
        ready, _, _ = select.select([fd], [], [], timeout_s)
    finally:
        os.close(fd)
    return bool(ready)
