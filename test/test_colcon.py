"""The repository builds with colcon as an ament_python package, and its install space is what
``ros2 run`` / ``ros2 pkg prefix`` / ``ament_index_python`` expect (README, "On a real ROS 2
Jazzy install").

One ``colcon build`` (colcon-common-extensions, pinned in requirements.txt) in a throwaway
workspace whose ``src/drill_twin`` is a symlink to this repository; the tests below check its
install space, a sourced ``install/setup.bash`` in a fresh shell, the installed
``simulator_node --help``, and ``colcon test`` running pytest on the suite (one small file of
it: the whole suite is ``make test``; running it again inside the suite would double its time).
"""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
import xml.etree.ElementTree as ET
from configparser import ConfigParser
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGE = "drill_twin"
NODE_SCRIPTS = ("simulator_node", "controller_node", "recorder_node", "observer_node")
COLCON_TEST_FILE = "test/test_package_xml.py"     # fast, pure, owned with this test
TIMEOUT_S = 300.0                                  # only a hang gets near it


def _colcon() -> Path:
    exe = Path(sys.executable).with_name("colcon")
    if not exe.is_file():
        pytest.fail(f"colcon is not installed next to {sys.executable}: it is pinned in "
                    "requirements.txt (colcon-common-extensions); run `make venv`")
    return exe


def _clean_env(ws: Path) -> dict:
    """This environment without any ROS/colcon workspace already sourced (so what the checks
    see comes from the new install space), colcon's own settings kept out of ~."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("AMENT_PREFIX_PATH", "COLCON_PREFIX_PATH", "PYTHONPATH",
                        "CMAKE_PREFIX_PATH", "COLCON_CURRENT_PREFIX", "PYTEST_ADDOPTS")}
    env["COLCON_HOME"] = str(ws / "colcon_home")
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def _run(argv, ws: Path, what: str, **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run(argv, cwd=ws, env=_clean_env(ws), capture_output=True, text=True,
                          timeout=TIMEOUT_S, **kw)
    if proc.returncode != 0:
        logs = sorted((ws / "log").glob("latest*/**/stdout_stderr.log"))
        tail = "\n".join(p.read_text(errors="replace")[-3000:] for p in logs)
        pytest.fail(f"{what} exited {proc.returncode}:\n{proc.stdout[-3000:]}\n"
                    f"{proc.stderr[-3000:]}\n{tail}")
    return proc


def _sourced(ws: Path, command: str) -> subprocess.CompletedProcess:
    """``command`` in a fresh bash that sourced the workspace's install/setup.bash."""
    script = f"source {shlex.quote(str(ws / 'install' / 'setup.bash'))} && {command}"
    return _run(["bash", "--noprofile", "--norc", "-c", script], ws, f"bash -c {script!r}")


@pytest.fixture(scope="module")
def ws(tmp_path_factory) -> Path:
    ws = tmp_path_factory.mktemp("colcon_ws")
    (ws / "src").mkdir()
    (ws / "src" / PACKAGE).symlink_to(REPO, target_is_directory=True)
    _run([str(_colcon()), "build", "--base-paths", "src"], ws, "colcon build")
    return ws


def _prefix(ws: Path) -> Path:
    return ws / "install" / PACKAGE


def _console_scripts() -> list[str]:
    """Console scripts as setup.py declares them, read from setup.py's own text (installed
    metadata can be stale: an old drill_twin.egg-info in the source tree shadows it)."""
    import ast

    for node in ast.walk(ast.parse((REPO / "setup.py").read_text())):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == "console_scripts":
                    return [ast.literal_eval(e).split("=")[0].strip() for e in value.elts]
    raise AssertionError("setup.py declares no console_scripts")


def test_console_scripts_where_ros2_run_looks(ws):
    """``ros2 run drill_twin X`` runs ``<prefix>/lib/drill_twin/X``."""
    scripts = _console_scripts()
    assert set(NODE_SCRIPTS) <= set(scripts)
    cfg = ConfigParser()
    cfg.read(REPO / "setup.cfg")
    assert cfg["install"]["install_scripts"] == f"$base/lib/{PACKAGE}"
    for name in scripts:
        path = _prefix(ws) / "lib" / PACKAGE / name
        assert path.is_file() and os.access(path, os.X_OK), f"{path} missing or not executable"


def test_config_files_in_the_share_directory(ws):
    """Every ``config/case*.yaml`` of the repository (whatever cases exist) lands unchanged in
    ``$(ros2 pkg prefix drill_twin)/share/drill_twin/config/``."""
    shipped = sorted(REPO.glob("config/case*.yaml"))
    assert shipped, "the repository ships no config/case*.yaml"
    installed = _prefix(ws) / "share" / PACKAGE / "config"
    assert sorted(p.name for p in installed.glob("case*.yaml")) == [p.name for p in shipped]
    for src in shipped:
        assert (installed / src.name).read_bytes() == src.read_bytes(), src.name


def test_ament_index_and_package_manifest(ws):
    share = _prefix(ws) / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / PACKAGE).is_file()
    manifest = share / PACKAGE / "package.xml"
    assert ET.parse(manifest).getroot().findtext("name") == PACKAGE
    assert manifest.read_bytes() == (REPO / "package.xml").read_bytes()
    layouts = sorted(p.name for p in (REPO / "docs" / "foxglove").glob("*.json"))
    assert layouts and sorted(p.name for p in (share / PACKAGE / "foxglove").glob("*.json")) \
        == layouts


def test_sourced_install_finds_the_package(ws):
    """After ``source install/setup.bash``: ament_index_python finds the share directory and
    the prefix (what ``ros2 pkg prefix`` prints), and Python imports the installed package."""
    probe = ("import ament_index_python as a, drill_twin; "
             "print(a.get_package_share_directory('drill_twin')); "
             "print(a.get_package_prefix('drill_twin')); print(drill_twin.__file__)")
    out = _sourced(ws, f"{shlex.quote(sys.executable)} -c {shlex.quote(probe)}")
    share, prefix, module = out.stdout.strip().splitlines()[-3:]
    assert Path(share) == _prefix(ws) / "share" / PACKAGE
    assert Path(prefix) == _prefix(ws)
    assert Path(module).is_relative_to(_prefix(ws) / "lib"), module
    # the rig's Fast DDS profile is package data: installed beside its module
    profile = Path(module).parent / "live" / "fastdds_profile.xml"
    assert profile.read_bytes() == (REPO / PACKAGE / "live" / "fastdds_profile.xml").read_bytes()


def test_installed_simulator_node_help_runs(ws):
    """The script ``ros2 run drill_twin simulator_node --help`` would start, found the way
    ros2 run finds it (the package prefix from the ament index), run in the sourced shell."""
    find = ("import ament_index_python as a, os; "
            "print(os.path.join(a.get_package_prefix('drill_twin'), 'lib', 'drill_twin', "
            "'simulator_node'))")
    exe = f"$({shlex.quote(sys.executable)} -c {shlex.quote(find)})"
    out = _sourced(ws, f'"{exe}" --help')
    assert out.stdout.startswith("usage: simulator_node"), out.stdout[:300]
    for parameter in ("dt_s", "clock_mode", "publish_rate_hz"):
        assert parameter in out.stdout


def test_colcon_test_runs_the_suite_with_pytest(ws):
    """``colcon test`` runs the package's tests with pytest (setup.py's ``test`` extra) and
    ``colcon test-result`` sees them pass."""
    _run([str(_colcon()), "test", "--base-paths", "src", "--packages-select", PACKAGE,
          "--pytest-args", COLCON_TEST_FILE], ws, "colcon test")
    junit = ws / "build" / PACKAGE / "pytest.xml"
    assert junit.is_file(), "colcon test did not run pytest (no pytest.xml)"
    suite = ET.parse(junit).getroot()
    suite = suite if suite.tag == "testsuite" else suite.find("testsuite")
    cases = suite.findall("testcase")
    bad = [f"{c.get('name')}: {e.get('message')}" for c in cases
           for e in (c.find("failure"), c.find("error")) if e is not None]
    assert len(cases) >= 2 and not bad, bad
    assert any(c.get("name") == "test_package_xml_is_valid_format_3" for c in cases)
    result = _run([str(_colcon()), "test-result", "--test-result-base", "build"], ws,
                  "colcon test-result")
    assert f"{len(cases)} tests, 0 errors, 0 failures" in result.stdout
