"""``drill-twin rig`` end to end in this process: one check of the config per run."""

from drill_twin.cli.main import main
from drill_twin.rig import RigConfig


def test_a_rig_run_checks_its_config_once(monkeypatch, capsys):
    """The check loads the case file and builds the controller: once per run, not twice."""
    calls = []
    real = RigConfig.check

    def counting(self):
        calls.append(self)
        return real(self)

    monkeypatch.setattr(RigConfig, "check", counting)
    assert main(["rig", "--duration", "0.5", "--quiet"]) == 0
    assert "50 closed-loop steps (0.50 s simulated)" in capsys.readouterr().out
    assert len(calls) == 1
