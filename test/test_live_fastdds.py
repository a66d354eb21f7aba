"""The rig's Fast DDS profile (drill_twin/live/fastdds.py): the shipped file is one Fast DDS
reads without an error and sets the data readers' heartbeat response delay to zero; the rig
points FASTRTPS_DEFAULT_PROFILES_FILE at it for its own participants and for every process it
starts, and keeps a profile the environment already names. (What it buys, a set-point ramp
on ``--processes`` several times faster with the same trajectory, is measured by
``benchmarks/bench_setpoint_ack.py``, not timed here.)"""

import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from drill_twin.live import fastdds
from drill_twin.live.parent import child_environment

NS = {"dds": "http://www.eprosima.com"}

PROBE = """
import rclpy
from std_msgs.msg import Float64
rclpy.init()
node = rclpy.create_node("fastdds_probe")
node.create_subscription(Float64, "probe", lambda _m: None, 10)
node.destroy_node()
rclpy.shutdown()
print("ok")
"""


def _probe(profile) -> subprocess.CompletedProcess:
    env = {**os.environ, fastdds.PROFILE_ENV: str(profile)}
    return subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                          env=env, timeout=120)


def test_the_profile_is_installed_with_the_package_and_sets_only_the_reader_delay():
    assert fastdds.PROFILE.is_file()
    root = ET.parse(fastdds.PROFILE).getroot()
    readers = root.findall("dds:profiles/dds:data_reader", NS)
    assert len(readers) == 1 and readers[0].get("is_default_profile") == "true"
    assert [e.tag.split("}")[1] for e in root.find("dds:profiles", NS)] == ["data_reader"]
    times = readers[0].find("dds:times", NS)
    assert [e.tag.split("}")[1] for e in times] == ["heartbeatResponseDelay"]
    delay = times.find("dds:heartbeatResponseDelay", NS)
    assert (delay.find("dds:sec", NS).text, delay.find("dds:nanosec", NS).text) == ("0", "0")


def test_fast_dds_reads_the_profile_without_an_error_and_says_so_for_a_broken_one(tmp_path):
    """Fast DDS logs its XML errors to standard output."""
    good = _probe(fastdds.PROFILE)
    said = good.stdout + good.stderr
    assert good.returncode == 0 and good.stdout.splitlines()[-1] == "ok", said
    assert "XMLPARSER" not in said and "rror" not in said, said
    broken = tmp_path / "broken.xml"
    broken.write_text(fastdds.PROFILE.read_text().replace("</dds>", ""))
    bad = _probe(broken)
    assert "XMLPARSER" in bad.stdout + bad.stderr          # the check above can fail


def test_the_rig_names_the_profile_unless_the_environment_names_one():
    assert fastdds.changes({}) == {fastdds.PROFILE_ENV: str(fastdds.PROFILE)}
    assert fastdds.changes({fastdds.PROFILE_ENV: "/mine.xml"}) == {}
    child = child_environment({"PATH": "/bin"})
    assert child[fastdds.PROFILE_ENV] == str(fastdds.PROFILE) and child["PATH"] == "/bin"
    assert child_environment({fastdds.PROFILE_ENV: "/mine.xml"})[fastdds.PROFILE_ENV] \
        == "/mine.xml"


@pytest.mark.parametrize("given", [None, "/users/own.xml"])
def test_an_in_process_rig_context_keeps_the_profile_in_the_environment(given):
    """Kept after the init: the participant (and Fast DDS's reading of the file) comes with
    the context's first node, after rclpy.init returns."""
    code = ("import os, rclpy\n"
            "from drill_twin.rig import RigConfig\n"
            "from drill_twin.rig.context import init_context\n"
            "c = rclpy.Context()\n"
            "init_context(c, RigConfig())\n"
            f"print(os.environ.get({fastdds.PROFILE_ENV!r}))\n"
            "rclpy.shutdown(context=c)\n")
    env = {k: v for k, v in os.environ.items() if k != fastdds.PROFILE_ENV}
    if given is not None:
        env[fastdds.PROFILE_ENV] = given
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == (given or str(fastdds.PROFILE))
