"""What the figures show: lines that are equal stay visible (the plot's thrusts, the closed-loop envelope's
reachable speed) and the envelope's legend says where its time-domain checks sit.  Each figure is caught before
it is written (output.finish), and its lines and legend read."""

import numpy as np
import pytest

from aerostat_ros.studies import output
from aerostat_ros.studies.closed_loop import ClosedLoopPoint
from aerostat_ros.studies.envelope import EnvelopePoint


@pytest.fixture
def figures(monkeypatch, tmp_path):
    caught = []

    def catch(fig, path, title):
        caught.append(fig)
        return path
    monkeypatch.setattr(output, "finish", catch)
    yield caught
    for fig in caught:
        output.plt.close(fig)


def line(ax, label):
    return next(ln for ln in ax.get_lines() if ln.get_label() == label)


def test_equal_thrusts_both_show(figures, tmp_path):
    from aerostat_ros.cli.plot import plot

    t = np.linspace(0.0, 10.0, 50)
    f = np.column_stack([np.full(50, 10.0), np.full(50, 20.0), np.full(50, 10.0), np.full(50, 20.0)])
    plot({"thrust_n": (t, f), "east": (t, t), "north": (t, 0 * t)}, tmp_path, "run")
    ax = figures[2].axes[0]
    for under, over in (("f1", "f3"), ("f2", "f4")):        # equal pairs: the one on top is thinner and dashed
        a, b = line(ax, under), line(ax, over)
        assert np.array_equal(a.get_ydata(), b.get_ydata())
        assert b.get_zorder() > a.get_zorder() and b.get_linewidth() < a.get_linewidth()
        assert b.get_linestyle() != a.get_linestyle()


def test_the_reachable_speed_shows_over_a_closed_loop_equal_to_it(figures, tmp_path):
    points = [ClosedLoopPoint(r, 100.0, 4.0 + r, 2.0, 4.0 + r, True, 0.1, -0.1) for r in (0.1, 0.2, 0.3)]
    output.closed_loop_figure(tmp_path / "cl.png", points)
    ax = figures[0].axes[0]
    reachable, closed = line(ax, "reachable (largest thrust)"), line(ax, "closed loop")
    assert np.array_equal(reachable.get_ydata(), closed.get_ydata())
    assert reachable.get_zorder() > closed.get_zorder() and reachable.get_marker() not in (None, "None", "")
    assert reachable.get_linewidth() < closed.get_linewidth()


def test_the_envelope_legend_says_where_its_checks_sit(figures, tmp_path):
    points = [EnvelopePoint(r, 100.0, 40.0, 1.0, True, below_thrust_n=34.0, below_decays=True, above_thrust_n=46.0,
                            above_grows=True) for r in (0.1, 0.2)]
    output.envelope_figure(tmp_path / "env.png", points)
    texts = [t.get_text() for t in figures[0].axes[0].get_legend().get_texts()]
    assert any("0.85 X_T,max" in t and "decays" in t for t in texts), texts
    assert any("1.15 X_T,max" in t and "grows" in t for t in texts), texts


def test_the_suites_figure_has_a_line_per_policy_and_radius(figures, tmp_path):
    from aerostat_ros.gym.evaluation import SuiteScore, twr_figure

    def score(policy, regime, twr10, twr50):
        return SuiteScore(policy, "small", regime, "station_keeping", 0.0, twr10, twr50, 0.0, 0, 0, 0.0, ())

    results = [score("lqr", "calm", 0.9, 1.0), score("lqr", "light", 0.8, 1.0), score("zero", "calm", 0.1, 0.5),
               score("zero", "light", 0.1, 0.5)]
    twr_figure(tmp_path / "rl.png", results)
    ax = figures[0].axes[0]
    assert list(line(ax, "lqr TWR10").get_ydata()) == [0.9, 0.8]
    assert list(line(ax, "zero TWR50").get_ydata()) == [0.5, 0.5]     # equal values: still a line of its own
    assert [t.get_text().split("\n")[0] for t in ax.get_xticklabels()] == ["calm", "light"]


def test_a_runs_plots_show_the_thrust_limit_the_tilts_the_lateral_channels_the_estimate_and_the_setpoints(
        figures, tmp_path):
    """What a user looks for (issue 39): the thrust limit the thrusters sit on, the tilts, v, p and r, the estimate
    beside the truth and the position setpoints.  The failing case: a run without them, and no limit given, has
    none of those lines."""
    from aerostat_ros.cli.plot import plot

    t = np.linspace(0.0, 10.0, 50)
    run = {"thrust_n": (t, np.full((50, 4), 100.0)), "tilt_deg": (t, np.column_stack([t, -t, t, -t])),
           "east": (t, t), "north": (t, 0 * t), "v": (t, 0.1 * t), "p": (t, 0 * t), "r": (t, 0.01 * t),
           "estimate_east": (t, t + 0.5), "estimate_north": (t, 0 * t), "setpoint_en": np.array([[10.0, 0.0]])}
    plot(run, tmp_path, "run", thrust_max_n=100.0)
    longitudinal, lateral, thrusters, track = figures
    assert [ax.get_ylabel() for ax in lateral.axes][:3] == ["v (m/s)", "p (rad/s)", "r (rad/s)"]
    assert np.array_equal(lateral.axes[0].get_lines()[0].get_ydata(), 0.1 * t)
    limit = line(thrusters.axes[0], "limit")
    assert set(limit.get_ydata()) == {100.0}                       # the thrusts sit on it
    assert np.array_equal(line(thrusters.axes[1], "delta2").get_ydata(), -t)
    assert np.array_equal(line(track.axes[0], "estimate").get_xdata(), t + 0.5)
    assert np.array_equal(line(track.axes[0], "setpoint").get_xdata(), [10.0])
    bare = {"east": (t, t), "north": (t, 0 * t)}
    plot(bare, tmp_path, "bare")
    labels = {ln.get_label() for fig in figures[4:] for ax in fig.axes for ln in ax.get_lines()}
    assert not labels & {"limit", "estimate", "setpoint", "delta1"}
