"""The paper's behaviours (docs/model.md §15, C1-C9) judged on a case's response data.

The checks take the data as the `responses` study writes it (one {"t", channel: array} per run), so they run
on fresh results and on a CSV read back alike.  Each verdict comes from the time series against what the paper
**states** for that set-up (50 N converges and 100 N diverges for the 150 kg nacelle, ...: the tables below),
never from the model's own linear prediction; a run the paper says nothing about is reported, not judged.
The same functions serve `aerostat-study` and the test suite, which also feeds them responses built to violate
each check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.linear import trim_forward

# --- what the paper states (docs/model.md §15) ------------------------------------------------------------------
CONVERGES, DIVERGES, LIGHTLY_DAMPED, SUSTAINED = "converges", "diverges", "lightly damped", "sustained"
# forward thrust step (N) -> the fate of the hull oscillation for the baseline 150 kg nacelle, any sling length
# and side speed (C3, C4, C5, C6)
PAPER_THRUST_FATE = {50.0: CONVERGES, 100.0: DIVERGES}
# (nacelle mass kg, thrust N) -> its fate at fixed total mass (C8)
PAPER_MASS_FATE = {(150.0, 100.0): DIVERGES, (150.0, 150.0): DIVERGES,
                   (300.0, 100.0): LIGHTLY_DAMPED, (300.0, 150.0): SUSTAINED,
                   (600.0, 100.0): CONVERGES, (600.0, 150.0): CONVERGES}
BASELINE_NACELLE_KG = 150.0
HULL_CHANNELS = ("w", "q", "lx")

# --- how a fate is read off a time series ------------------------------------------------------------------
DIVERGENCE_GROWTH = 10.0        # §15: peak over [100, 150] s >= 10x the peak over [20, 40] s
CONVERGED_FRACTION = 0.5        # converges: the last quarter's peak below this fraction of the run's peak
LIGHT_DAMPING_FRACTION = 0.01   # lightly damped: converges, but keeps more than this of its peak over AFTER_START_S
AFTER_START_S = (20.0, 60.0)    # a window after the start transient (the first swing of the thrust step)
SUSTAINED_SPREAD = 0.25         # sustained: last-quarter peak within 25 % of the third quarter's
HULL_BAND_HZ = (0.01, 0.2)      # the long-period hull mode (periods 5-100 s)
SWING_BAND_HZ = (0.1, 2.0)      # the short-period nacelle swing (0.5-10 s)


@dataclass(frozen=True)
class Check:
    """One verdict of docs/model.md §15 on a run's data (``judged`` False: the paper says nothing here)."""
    id: str
    passed: bool
    detail: str
    judged: bool = True          # False: the paper states nothing for this set-up (reported, not a verdict)


class WindowError(ValueError):
    """A check reads a time window the run does not reach."""


def peak(d, name, t0, t1):
    t = d["t"]
    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    if not np.any(sel) or t[-1] < t1 - 1e-9:
        raise WindowError(f"the check reads {name} over [{t0:g}, {t1:g}] s; the run ends at {t[-1]:g} s")
    return float(np.max(np.abs(d[name][sel])))


def dominant_period(d, name, band_hz, t0=0.0, pad=16):
    """Period (s) of the largest spectral peak of a channel within a frequency band, from t0 on."""
    t = d["t"]
    sel = t >= t0
    y = d[name][sel] - d[name][sel].mean()
    n = len(y) * pad
    spec = np.abs(np.fft.rfft(y * np.hanning(len(y)), n))
    f = np.fft.rfftfreq(n, t[1] - t[0])
    band = (f >= band_hz[0]) & (f <= band_hz[1])
    return float(1.0 / f[band][np.argmax(spec[band])])


def hull_period(d, name="q"):
    """The long-period hull mode's period: the spectral peak of a rate channel from 20 s on, below the nacelle
    swing's frequency (taken from lx)."""
    swing_hz = 1.0 / dominant_period(d, "lx", SWING_BAND_HZ)
    return dominant_period(d, name, (HULL_BAND_HZ[0], min(HULL_BAND_HZ[1], 0.8 * swing_hz)), 20.0)


def quarter_peaks(d, name):
    """Peaks of a channel over the four quarters of the run."""
    end = d["t"][-1]
    return [peak(d, name, k * end / 4, (k + 1) * end / 4) for k in range(4)]


def diverges(d, name):
    """§15: the peak over [100, 150] s is at least 10x the peak over [20, 40] s."""
    return peak(d, name, 100, 150) >= DIVERGENCE_GROWTH * peak(d, name, 20, 40)


def converges(d, name, fraction=CONVERGED_FRACTION):
    """The peak over the last quarter is below ``fraction`` of the whole run's (a channel that stays at zero
    counts as converged)."""
    whole = peak(d, name, 0, d["t"][-1])
    return whole < 1e-9 or quarter_peaks(d, name)[3] < fraction * whole


def lightly_damped(d, name):
    """Converges, but slowly: the last quarter keeps more than LIGHT_DAMPING_FRACTION of the peak over
    AFTER_START_S."""
    return converges(d, name) and quarter_peaks(d, name)[3] > LIGHT_DAMPING_FRACTION * peak(d, name, *AFTER_START_S)


def sustained(d, name):
    """A bounded oscillation that neither dies nor keeps growing: the last two quarters' peaks agree within
    SUSTAINED_SPREAD and the oscillation has not converged."""
    _, _, third, last = quarter_peaks(d, name)
    return not converges(d, name) and third > 0 and abs(last / third - 1) < SUSTAINED_SPREAD


FATE_TESTS = {CONVERGES: converges, DIVERGES: diverges, LIGHTLY_DAMPED: lightly_damped, SUSTAINED: sustained}


def has_fate(d, fate, names=HULL_CHANNELS):
    """Every channel in ``names`` shows ``fate`` (one of FATE_TESTS)."""
    return all(FATE_TESTS[fate](d, n) for n in names)


def paper_fate(thrust_n, nacelle_mass_kg=BASELINE_NACELLE_KG):
    """What the paper states for a thrust step (and nacelle mass), or None where it states nothing."""
    if nacelle_mass_kg == BASELINE_NACELLE_KG and thrust_n in PAPER_THRUST_FATE:
        return PAPER_THRUST_FATE[thrust_n]
    return PAPER_MASS_FATE.get((nacelle_mass_kg, thrust_n))


def _nacelle_kg(params, run):
    return run.changes.get("nacelle_mass_kg", params.nacelle_mass_kg)


def _model(params, run):
    return Model(params.replace(**run.changes))


def _fmt(values):
    return ", ".join(f"{v:.3g}" for v in values)


def zero_input(params, results):
    runs = sorted(results, key=lambda r: r[0].u0_mps)
    out = []
    small_run, small = runs[0]
    u0 = small_run.u0_mps
    u = small["u"]
    wiggle = float(np.max(u - np.minimum.accumulate(u)))
    end = small["t"][-1]
    width = 10.0
    falls = {}
    for name in ("w", "lx"):
        peaks = np.array([peak(small, name, a, a + width) for a in np.arange(0.0, end - width + 1e-9, width)])
        falls[name] = bool(peaks[1] < peaks[0] and np.all(np.diff(peaks) < 0))
    ok = wiggle < 0.01 * u0 and u[-1] < 0.5 * u0 and all(falls.values())
    out.append(Check("C1", ok, f"u0 = {u0:g} m/s: u decays to {u[-1]:.3g} m/s (wiggle {wiggle:.2g}); "
                               f"w, lx window peaks keep falling: {falls}"))
    if len(runs) > 1:
        big_run, big = runs[-1]
        ok = True
        notes = []
        for name in ("w", "q", "lx"):
            first, later, after = peak(big, name, 0, 10), peak(big, name, 10, 60), peak(big, name, 60, big["t"][-1])
            t_peak = float(big["t"][np.argmax(np.abs(big[name]))])
            good = t_peak > 10 and later > 1.2 * first and after < later
            ok &= good
            notes.append(f"{name} peaks at {t_peak:.0f} s")
        ratio = (peak(big, "w", 0, big["t"][-1]) / big_run.u0_mps) / (peak(small, "w", 0, end) / u0)
        ok &= ratio > 5
        out.append(Check("C2", bool(ok), f"u0 = {big_run.u0_mps:g} m/s: grows then attenuates ({', '.join(notes)}); "
                                         f"peak |w|/u0 is {ratio:.1f}x the u0 = {u0:g} case"))
    return out


def _not_stated(check, label, run):
    return Check(check, True, f"{label}: not judged: the paper states nothing for X_T = {run.thrust_n:g} N "
                              f"(it does for {', '.join(f'{t:g}' for t in PAPER_THRUST_FATE)} N)", judged=False)


def zero_state(params, results):
    """C3 (50 N: u rises overdamped to its trim, w, q, lx converge) and C4 (100 N: w, q, lx diverge)."""
    out = []
    for run, d in results:
        fate = paper_fate(run.thrust_n, _nacelle_kg(params, run))
        if fate == CONVERGES:
            u_trim = trim_forward(_model(params, run), run.thrust_n).speed_mps
            u = d["u"]
            overshoot = u.max() / u_trim - 1
            settles = abs(u[-1] - u_trim) < 0.01 * u_trim
            wiggle = np.max(np.maximum.accumulate(u) - u)
            converged = has_fate(d, CONVERGES)
            ok = overshoot < 0.01 and wiggle < 0.01 * u_trim and settles and converged
            out.append(Check("C3", bool(ok), f"{run.label}: u -> {u[-1]:.4g} m/s (steady {u_trim:.4g}), overshoot "
                                             f"{100 * overshoot:.2f} %, dips {wiggle:.2g} m/s; w, q, lx converge: "
                                             f"{converged}"))
        elif fate == DIVERGES:
            grows = {n: peak(d, n, 100, 150) / max(peak(d, n, 20, 40), 1e-300) for n in HULL_CHANNELS}
            ok = has_fate(d, DIVERGES)
            out.append(Check("C4", bool(ok), f"{run.label}: w, q, lx diverge: {ok} (growth from [20, 40] s to "
                                             f"[100, 150] s: " + ", ".join(f"{n} x{g:.3g}" for n, g in grows.items())
                                             + f"; the paper's divergence is x{DIVERGENCE_GROWTH:g})"))
        else:
            out.append(_not_stated("C3/C4", run.label, run))
    return out


def coupling(params, results):
    """C5: with a side speed v0, u, q, lx as without it; p repeats q's period and ly lx's; at 50 N everything
    converges, at 100 N w, q, lx diverge."""
    out = []
    by_group = {}
    for run, d in results:
        by_group.setdefault(run.group, {})[run.v0_mps] = (run, d)
    for group, runs in by_group.items():
        side = [(r, d) for v, (r, d) in runs.items() if v != 0.0]
        ref = runs.get(0.0)
        for run, d in side:
            notes, ok = [], True
            if ref is not None:
                ratios = {n: peak(d, n, 0, d["t"][-1]) / max(peak(ref[1], n, 0, d["t"][-1]), 1e-12)
                          for n in ("u", "w", "q", "lx")}
                ok &= abs(ratios["u"] - 1) < 0.1
                notes.append("peaks against v0 = 0: " + ", ".join(f"{n} x{r:.2f}" for n, r in ratios.items()))
            tp, tq = hull_period(d, "p"), hull_period(d, "q")
            tly, tlx = (dominant_period(d, n, SWING_BAND_HZ) for n in ("ly", "lx"))
            like = abs(tp / tq - 1) < 0.15 and abs(tly / tlx - 1) < 0.15
            ok &= like
            notes.append(f"p period {tp:.1f} s vs q {tq:.1f} s, ly {tly:.2f} s vs lx {tlx:.2f} s")
            fate = paper_fate(run.thrust_n, _nacelle_kg(params, run))
            if fate == CONVERGES:
                settled = has_fate(d, CONVERGES, ("w", "q", "lx", "p", "ly", "v", "r"))
                ok &= settled
                notes.append(f"everything converges ({settled})")
            elif fate == DIVERGES:
                grow = has_fate(d, DIVERGES)
                ok &= grow
                notes.append(f"w, q, lx diverge ({grow})")
            else:
                notes.append("stability not judged (the paper states 50 and 100 N)")
            out.append(Check("C5", bool(ok), f"{group}, {run.label}: " + "; ".join(notes)))
    return out


def _groups(results, key):
    groups = {}
    for run, d in results:
        groups.setdefault(run.group, []).append((run, d))
    return {g: sorted(rs, key=lambda r: r[0].changes[key]) for g, rs in groups.items()}


def fate_of(d, names=HULL_CHANNELS):
    """The fate the time series shows (the first of FATE_TESTS that every channel meets), or "unclear"."""
    for fate in (DIVERGES, CONVERGES, SUSTAINED):
        if has_fate(d, fate, names):
            return fate
    return "unclear"


def sling(params, results):
    """C6 (stability does not depend on l: each length meets the paper's fate for its thrust) and C7 (the swing
    period and lx amplitude grow with l, the hull period barely moves)."""
    out = []
    for group, runs in _groups(results, "sling_length_m").items():
        lengths = [r.changes["sling_length_m"] for r, _ in runs]
        seen = [fate_of(d) for _, d in runs]
        fate = paper_fate(runs[0][0].thrust_n, _nacelle_kg(params, runs[0][0]))
        if fate is not None:
            ok = all(has_fate(d, fate) for _, d in runs)
            detail = f"paper: {fate} for every l; seen {', '.join(seen)} for l = {_fmt(lengths)} m"
        else:
            ok = len(set(seen)) == 1 and seen[0] != "unclear"
            detail = f"the same fate for every l = {_fmt(lengths)} m: {', '.join(seen)}"
        out.append(Check("C6", bool(ok), f"{group}: {detail}"))
        swing = [dominant_period(d, "lx", SWING_BAND_HZ) for _, d in runs]
        amp = [peak(d, "lx", 0, d["t"][-1]) for _, d in runs]
        hull = [hull_period(d) for _, d in runs]
        spread = max(hull) / min(hull) - 1
        ok = bool(np.all(np.diff(swing) > 0) and np.all(np.diff(amp) > 0) and spread < 0.05)
        out.append(Check("C7", ok, f"{group}: swing period {_fmt(swing)} s and lx amplitude {_fmt(amp)} m grow "
                                   f"with l; hull period {_fmt(hull)} s (spread {100 * spread:.1f} %)"))
    return out


def mass(params, results):
    """C8 (the nacelle mass sets stability: each run meets the paper's fate, heavier is steadier) and C9 (the
    hull mode's frequency rises with mL)."""
    out = []
    by_thrust = {}
    for group, runs in _groups(results, "nacelle_mass_kg").items():
        masses = [r.changes["nacelle_mass_kg"] for r, _ in runs]
        worst = [peak(d, "w", 0, d["t"][-1]) for _, d in runs]
        ok = bool(np.all(np.diff(worst) < 0))
        notes = [f"peak |w| {_fmt(worst)} m/s falls with mL ({_fmt(masses)} kg)"]
        for run, d in runs:
            fate = paper_fate(run.thrust_n, run.changes["nacelle_mass_kg"])
            if fate is not None:
                met = has_fate(d, fate)
                ok &= met
                notes.append(f"{run.label} {fate}: {met}")
            by_thrust.setdefault(run.changes["nacelle_mass_kg"], {})[run.thrust_n] = d
        out.append(Check("C8", bool(ok), f"{group}: " + ", ".join(notes)))
        hull = [hull_period(d) for _, d in runs]
        out.append(Check("C9", bool(np.all(np.diff(hull) < 0)), f"{group}: hull-mode period {_fmt(hull)} s: the "
                                                                f"natural frequency rises with mL"))
    light = by_thrust.get(BASELINE_NACELLE_KG, {})
    if 100.0 in light and 150.0 in light:          # "more violent at 150 N"
        early = [peak(light[t], "w", 0, 100) for t in (100.0, 150.0)]
        ok = early[1] > 3 * early[0]
        out.append(Check("C8", bool(ok), f"mL = {BASELINE_NACELLE_KG:g} kg: more violent at 150 N than at 100 N "
                                         f"(peak |w| over [0, 100] s {_fmt(early)} m/s)"))
    return out


EVALUATORS = {"zero-input": zero_input, "zero-state": zero_state, "coupling": coupling, "sling": sling,
              "mass": mass}


def evaluate(case_name, params, results):
    """The §15 checks of a case on its results [(run, data)] (runs that faulted are left out)."""
    ok = [(r, d) for r, d in results if "fault" not in d]
    try:
        return EVALUATORS[case_name](params, ok)
    except WindowError as exc:         # a run shorter than the paper's: nothing to judge (said so, not a crash)
        return [Check(case_name, False, f"not judged: {exc} (the checks need the paper's durations)", judged=False)]
