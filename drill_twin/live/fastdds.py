"""The rig's Fast DDS profile: a reliable reader acknowledges a sample at once.

Before the state that a new set-point applies to goes out, the lockstep simulator waits until
every reader of ``/drill/speed_setpoint`` has acknowledged the set-point (DDS does not order
two topics; the simulator node's ``_wait_setpoint_acked``). A Fast DDS reliable reader answers
the writer's heartbeat only after its ``heartbeatResponseDelay``, 5 ms by default, so with a
reader in another process (``--processes``, an outside controller) every period of a ramped
set-point cost 5 ms or more: the standard battery's ``setpoint_ramp_down`` (130 s, a 60 s
ramp at 100 Hz) ran 44 s on ``drill-twin rig --processes``, and 11.5 s with this profile. In
one process the reader acknowledges as it takes the sample, and the profile changes nothing.

The profile (:data:`PROFILE`, ``fastdds_profile.xml``: the data readers' default profile)
sets that delay to zero and nothing else. The rig points :data:`PROFILE_ENV` at it for the
participants it creates (in ``os.environ`` at its in-process ``rclpy.init``, and kept there:
rmw_fastrtps creates the participant at the context's first node, and Fast DDS reads the file
then, once per process: :func:`drill_twin.rig.context.init_context`; at a node console
script's start; in the environment of each node process and outside controller it starts:
:func:`drill_twin.live.parent.child_environment`), unless the
environment names a profile file already: a user's own file is kept as it is (add this
file's ``<times>`` element to it for the same speed). Fast DDS reads the file when a process
creates its first participant, so a process whose first participant came before keeps the
default delay (correct, only slower), and a controller started by hand, outside the rig, has
the default unless its environment names this file (``drill-twin evaluate --controller-cmd``
starts it with it).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping

PROFILE_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"      # what Fast DDS 2.14 (Jazzy) reads
PROFILE = Path(__file__).with_name("fastdds_profile.xml")


def changes(environ: Mapping[str, str] | None = None) -> dict:
    """``{PROFILE_ENV: PROFILE}`` unless ``environ`` (default ``os.environ``) names a
    profile file already (then ``{}``: the user's own is kept)."""
    env = os.environ if environ is None else environ
    return {} if env.get(PROFILE_ENV, "") else {PROFILE_ENV: str(PROFILE)}
