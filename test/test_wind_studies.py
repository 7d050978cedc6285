"""The wind studies: gust responses (the hull goes with the air, then settles), turbulence statistics (seeded,
growing with the severity), and the same sweep on a Dask LocalCluster of two worker processes, a process pool
and serially, equal to the last bit."""

import dataclasses

import numpy as np
import pytest

from aerostat_ros.cli import study
from aerostat_ros.model.params import preset
from aerostat_ros.model.wind import WindConfig
from aerostat_ros.studies import gust, turbulence
from aerostat_ros.studies.parallel import SerialExecutor, make_executor

PARAMS = preset("demo_15m")
SHORT = turbulence.TurbulenceRun(WindConfig(mean_ned_mps=(0.0, -1.5, 0.0), turbulence="moderate"), 90.0)


def goes_with_the_gust(run, data, channel, sign):
    """The hull's velocity along the gust reaches most of the gust's amplitude, the gust's way, and is back near
    zero by the end (an aerostat is carried by a gust, then the air around it is still again)."""
    v = sign * np.asarray(data[channel])
    return bool(v.max() > 0.6 * run.amplitude_mps and abs(v[-1]) < 0.1 * run.amplitude_mps)


@pytest.mark.parametrize("axis, channel, sign", [("head gust (x)", "u", -1), ("side gust (y)", "v", -1),
                                                 ("vertical gust (z)", "w", -1)])
def test_a_gust_carries_the_hull_its_way_and_it_settles(axis, channel, sign):
    runs = [r for r in gust.runs((2.0,), duration_s=90.0) if r.axis == axis]
    ((run, data),) = gust.run_all_gusts(PARAMS, runs)
    assert goes_with_the_gust(run, data, channel, sign)
    assert not goes_with_the_gust(run, data, channel, -sign)          # the check can fail: not the other way
    calm = dataclasses.replace(run, amplitude_mps=1e-9)
    assert not goes_with_the_gust(run, gust.run_one((PARAMS, calm)), channel, sign)   # nor without a gust


def test_turbulence_statistics_are_seeded_and_grow_with_the_severity():
    a = turbulence.sweep(PARAMS, SHORT, [3, 3, 4])
    assert a[0] == a[1] and a[0] != a[2]
    by_level = {}
    for level in ("light", "moderate", "severe"):
        run = dataclasses.replace(SHORT, config=dataclasses.replace(SHORT.config, turbulence=level))
        by_level[level] = turbulence.summary(turbulence.sweep(PARAMS, run, [0, 1]))
    pitch = [by_level[k]["pitch_rms_deg"][0] for k in ("light", "moderate", "severe")]
    swing = [by_level[k]["swing_rms_deg"][0] for k in ("light", "moderate", "severe")]
    assert pitch[0] < pitch[1] < pitch[2] and swing[0] < swing[1] < swing[2]
    calm = dataclasses.replace(SHORT, config=WindConfig(mean_ned_mps=(0.0, -1.5, 0.0)))
    still = turbulence.summary(turbulence.sweep(PARAMS, calm, [0]))
    assert still["pitch_rms_deg"][0] < 1e-3 * pitch[0]          # a steady wind alone does not rock it


@pytest.mark.slow
def test_a_sweep_on_a_dask_cluster_of_two_processes_equals_the_serial_run_exactly():
    seeds = range(4)
    serial = turbulence.sweep(PARAMS, SHORT, seeds, SerialExecutor())
    with make_executor("dask", 2) as executor:
        import distributed

        client = executor._client
        assert isinstance(client, distributed.Client)
        assert len(client.scheduler_info()["workers"]) == 2
        on_dask = turbulence.sweep(PARAMS, SHORT, seeds, executor)
        where = client.run(lambda: __import__("os").getpid())
    with make_executor("process", 2) as executor:
        on_pool = turbulence.sweep(PARAMS, SHORT, seeds, executor)
    assert on_dask == serial and on_pool == serial
    assert len(set(where.values())) == 2 and __import__("os").getpid() not in where.values()


def test_the_cli_writes_the_turbulence_and_gust_outputs(tmp_path, capsys):
    assert study.main(["turbulence", "--seeds", "2", "--duration", "80", "--executor", "serial", "--no-progress",
                       "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "pitch_rms_deg" in out and (tmp_path / "turbulence.csv").stat().st_size > 0
    assert (tmp_path / "turbulence.png").stat().st_size > 10_000
    lines = (tmp_path / "turbulence.csv").read_text().splitlines()
    assert lines[0].startswith("seed,pitch_rms_deg") and len(lines) == 3
    assert study.main(["gust", "--amplitudes", "1", "--duration", "30", "--executor", "serial", "--no-progress",
                       "--out", str(tmp_path)]) == 0
    assert (tmp_path / "gust.png").stat().st_size > 10_000 and "head gust" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["turbulence", "--scheduler", "tcp://127.0.0.1:1"], "--scheduler needs --executor dask"),
    (["turbulence", "--executor", "dask", "--scheduler", "127.0.0.1:8786"], "tcp://HOST:PORT"),
    (["turbulence", "--seeds", "0"], "--seeds must be >= 1"),
    (["gust", "--amplitudes", "-1"], "positive"),
])
def test_bad_study_arguments_are_one_line_errors(argv, message, capsys, tmp_path):
    assert study.main(argv + ["--out", str(tmp_path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
