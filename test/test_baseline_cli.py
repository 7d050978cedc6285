"""aerostat_baseline, the first thing `make run` runs: the paper's baseline case printed, bad arguments refused
in one line with exit code 2."""


import pytest

from aerostat_ros.cli.baseline import main
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.linear import trim_forward


def test_prints_the_baseline_case_with_its_steady_speed(capsys):
    assert main(["--duration", "60"]) == 0
    out = capsys.readouterr().out
    assert "X_T = 50 N step, 60 s" in out
    assert f"trim {trim_forward(Model(), 50.0).speed_mps:.4f} m/s" in out
    assert "modes at trim:" in out and "hull long-period pitch" in out


def test_another_preset_and_thrust(capsys):
    assert main(["--preset", "stratospheric", "--thrust", "20", "--duration", "30"]) == 0
    assert "X_T = 20 N step, 30 s" in capsys.readouterr().out


@pytest.mark.parametrize("args, message", [
    (["--preset", "nonesuch"], "unknown preset"),
    (["--params", "/nonexistent/params.yaml"], "No such file"),
    (["--duration", "-5"], "--duration must be > 0"),
    (["--duration", "nan"], "--duration must be > 0"),
    (["--thrust", "inf"], "--thrust must be finite"),
    (["--thrust", "nan"], "--thrust must be finite"),
])
def test_bad_arguments_are_refused_in_one_line(args, message, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_thrust_the_model_cannot_fly_ends_with_the_fault_not_a_traceback(capsys):
    assert main(["--thrust", "1e30", "--duration", "10"]) == 1
    err = capsys.readouterr().err
    assert "the run stopped" in err and "Traceback" not in err
