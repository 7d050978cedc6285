"""aerostat-study: each subcommand on a small grid, its numbers checked against the paper's behaviours (docs/model.md
§15), its figures opened, its bad arguments refused in one line."""

import csv
import os

import numpy as np
import pytest
from matplotlib.image import imread

from aerostat_ros.cli.study import main
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.linear import max_real_part, trim_forward
from aerostat_ros.model.params import preset
from aerostat_ros.studies import checks, envelope, responses

PARAMS = preset("demo_15m")


def run_cli(*args):
    return main([*args, "--no-progress"])


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def png_size(path):
    img = imread(path)
    return img.shape[1], img.shape[0]          # (width, height) in pixels


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    return tmp_path_factory.mktemp("study")


# (case, figure size in pixels: 600 x 240 per panel; channels down, thrust groups across)
RESPONSE_CASES = [("zero-input", (600, 960), {"C1", "C2"}), ("zero-state", (600, 960), {"C3", "C4"}),
                  ("coupling", (2400, 960), {"C5"}), ("sling", (1200, 960), {"C6", "C7"}),
                  ("mass", (1200, 960), {"C8", "C9"})]


@pytest.mark.parametrize("case, size, expected", RESPONSE_CASES)
def test_responses_data_satisfy_the_papers_checks(out, case, size, expected, capsys):
    assert run_cli("responses", "--case", case, "--out", str(out), "--executor", "serial") == 0
    stem = case.replace("-", "_")
    results = responses.read_csv(out / f"{stem}.csv")
    assert len(results) == len(responses.make_case(case).runs)
    found = checks.evaluate(case, PARAMS, results)
    assert {c.id for c in found} == expected
    failed = [f"{c.id}: {c.detail}" for c in found if not c.passed]
    assert not failed, failed
    assert png_size(out / f"{stem}.png") == size
    printed = capsys.readouterr().out
    assert all(f"{c} pass" in printed for c in expected)


def test_zero_state_numbers_directly(out):
    """C3/C4 from the CSV, without the checks module: u settles at the trim speed at 50 N, w grows at 100 N."""
    run_cli("responses", "--case", "zero-state", "--out", str(out), "--executor", "serial")
    rows = read_rows(out / "zero_state.csv")
    by = {}
    for r in rows:
        by.setdefault(float(r["thrust_n"]), []).append((float(r["t_s"]), float(r["u"]), float(r["w"])))
    t50, u50, _ = np.array(by[50.0]).T
    assert t50[-1] == pytest.approx(200.0)
    u_trim = trim_forward(Model(PARAMS), 50.0).speed_mps
    assert u50[-1] == pytest.approx(u_trim, rel=0.01) and u50.max() < 1.01 * u_trim
    t100, _, w100 = np.array(by[100.0]).T
    late = np.abs(w100[(t100 >= 100) & (t100 <= 150)]).max()
    early = np.abs(w100[(t100 >= 20) & (t100 <= 40)]).max()
    assert late >= 10 * early


def test_a_smaller_grid_and_the_case_options(out):
    small = out / "small"
    assert run_cli("responses", "--case", "sling", "--slings", "2", "8", "--thrusts", "50", "--duration", "120",
                   "--out", str(small), "--executor", "thread", "--workers", "2") == 0
    results = responses.read_csv(small / "sling.csv")
    assert sorted(r.changes["sling_length_m"] for r, _ in results) == [2.0, 8.0]
    assert all(d["t"][-1] == pytest.approx(120.0) for _, d in results)
    swing = {r.changes["sling_length_m"]: checks.dominant_period(d, "lx", checks.SWING_BAND_HZ) for r, d in results}
    assert swing[8.0] > 1.5 * swing[2.0]
    assert png_size(small / "sling.png") == (600, 960)


def test_envelope_is_monotonic_confirmed_and_matches_the_thresholds(out):
    env = out / "env"
    assert run_cli("envelope", "--points", "6", "--ratio-min", "0.1", "--ratio-max", "2.5", "--out", str(env)) == 0
    rows = read_rows(env / "envelope.csv")
    assert list(rows[0]) == ["mass_ratio", "nacelle_mass_kg", "max_thrust_n", "max_speed_mps"]
    ratio = np.array([float(r["mass_ratio"]) for r in rows])
    thrust = np.array([float(r["max_thrust_n"]) for r in rows])
    speed = np.array([float(r["max_speed_mps"]) for r in rows])
    assert np.allclose(ratio, np.linspace(0.1, 2.5, 6))
    assert np.all(np.diff(thrust) > 0) and np.all(np.diff(speed) > 0)              # C10
    total = PARAMS.derived.total_mass_kg
    for r in rows:                                                                  # the definition, point by point
        mass = float(r["nacelle_mass_kg"])
        assert mass / (total - mass) == pytest.approx(float(r["mass_ratio"]), rel=1e-5)
        m = Model(PARAMS.replace(nacelle_mass_kg=mass))
        t_max = float(r["max_thrust_n"])
        assert max_real_part(m, t_max - 0.1) < 0 < max_real_part(m, t_max + 0.1)
        assert trim_forward(m, t_max).speed_mps == pytest.approx(float(r["max_speed_mps"]), rel=1e-4)
    conf = read_rows(env / "envelope_confirmation.csv")
    assert all(c["below_decays"] == "True" and c["above_grows"] == "True" for c in conf)
    assert png_size(env / "envelope.png") == (600, 560)


def test_envelope_point_at_the_demo_mass_ratio():
    """mL = 150 kg is the baseline: its threshold lies between the paper's stable 50 N and unstable 100 N."""
    total = PARAMS.derived.total_mass_kg
    ratio = 150.0 / (total - 150.0)
    (point,) = envelope.envelope(PARAMS, [ratio], confirm=True)
    assert point.nacelle_mass_kg == pytest.approx(150.0)
    assert 50.0 < point.max_thrust_n < 100.0 and point.confirmed


@pytest.mark.slow
def test_process_executor_gives_the_serial_results():
    ratios = [0.2, 1.0]
    serial = envelope.envelope(PARAMS, ratios, confirm=False)
    from aerostat_ros.studies.parallel import make_executor

    with make_executor("process", 2) as ex:
        parallel = envelope.envelope(PARAMS, ratios, confirm=False, executor=ex)
    assert [p.max_thrust_n for p in serial] == [p.max_thrust_n for p in parallel]


def _worker_threads(_):
    import os

    return os.environ.get("NUMBA_NUM_THREADS"), os.environ.get("OMP_NUM_THREADS")


@pytest.mark.parametrize("kind", ["process", "dask"])
def test_the_pools_workers_run_one_thread_and_the_callers_environment_is_its_own(kind, monkeypatch):
    from aerostat_ros.studies.parallel import ONE_THREAD, make_executor

    for name in ONE_THREAD:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")           # one the caller set: kept, and the workers take it
    before = dict(os.environ)
    with make_executor(kind, 1) as ex:
        assert ex.submit(_worker_threads, 0).result() == ("1", "3")
        assert dict(os.environ) == before                # while the pool runs, too
    assert dict(os.environ) == before


def test_modes_sling_moves_only_the_nacelle_mode(out, capsys):
    m = out / "modes"
    assert run_cli("modes", "--slings", "1", "5", "10", "--masses", "150", "300", "600", "--out", str(m)) == 0
    rows = read_rows(m / "modes.csv")

    def periods(sweep, mode):
        return [float(r["period_s"]) for r in sorted((r for r in rows if r["sweep"] == sweep and r["mode"] == mode),
                                                     key=lambda r: float(r["value"]))]

    swing = periods("sling_length_m", "nacelle short-period fore-aft")
    hull = periods("sling_length_m", "hull long-period pitch")
    assert len(swing) == len(hull) == 3
    assert np.all(np.diff(swing) > 0) and swing[-1] > 2.5 * swing[0]               # C7: like a pendulum
    assert max(hull) / min(hull) - 1 < 0.03                                       # C11: the hull mode barely moves
    hull_m = periods("nacelle_mass_kg", "hull long-period pitch")
    assert np.all(np.diff(hull_m) < 0)                                             # C9: frequency rises with mL
    table = capsys.readouterr().out
    assert "nacelle short-period fore-aft" in table and "hull long-period pitch" in table
    assert png_size(m / "modes.png") == (1200, 480)


@pytest.mark.parametrize("args, reason", [
    (["responses", "--case", "wobble"], "invalid choice"),
    (["responses", "--case", "mass", "--masses", "-150"], "must be a positive number"),
    (["envelope", "--points", "0"], "at least one point"),
    (["envelope", "--ratio-min", "2", "--ratio-max", "1"], "is above"),
    (["modes", "--slings", "0"], "must be a positive number"),
    (["envelope", "--workers", "0"], "--workers must be >= 1"),
    (["modes", "--preset", "nowhere"], "nowhere"),
])
def test_bad_arguments_exit_non_zero_with_one_line(args, reason, capsys, tmp_path):
    assert run_cli(*args, "--out", str(tmp_path)) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and reason in err, err


def test_a_bad_parameter_file_is_named(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("nacelle_mass_kg: -5.0\n")
    assert run_cli("modes", "--params", str(bad), "--out", str(tmp_path)) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "nacelle_mass_kg" in err


def test_a_run_shorter_than_the_checks_windows_is_not_judged_and_does_not_crash(tmp_path, capsys):
    from aerostat_ros.cli import study

    assert study.main(["responses", "--case", "zero-state", "--duration", "20", "--executor", "serial",
                       "--no-progress", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "n/a: not judged" in out and "the run ends at 20 s" in out
