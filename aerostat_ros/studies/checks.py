"""The paper's behaviours (docs/model.md §15, C1-C9) judged on a case's response data.

The checks take the data as the `responses` study writes it (one {"t", channel: array} per run), so they run
on fresh results and on a CSV read back alike.  Where §15 names the paper's grid (u0 = 3 / 6 m/s, 50 / 100 N,
150 / 300 / 600 kg) each check is stated for the grid given: C1 for the smallest u0 and C2 for the largest, C3 for
runs whose trim is stable and C4 for those whose trim is not, C8 as "heavier is more stable".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.linear import max_real_part, trim_forward

HULL_BAND_HZ = (0.01, 0.2)      # the long-period hull mode (periods 5-100 s)
SWING_BAND_HZ = (0.1, 2.0)      # the short-period nacelle swing (0.5-10 s)


@dataclass(frozen=True)
class Check:
    id: str
    passed: bool
    detail: str


def peak(d, name, t0, t1):
    t = d["t"]
    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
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


def diverges(d, name):
    """§15: the peak over [100, 150] s is at least 10x the peak over [20, 40] s."""
    return peak(d, name, 100, 150) >= 10 * peak(d, name, 20, 40)


def decays(d, name, fraction=0.5):
    """The peak over the last quarter is below ``fraction`` of the whole run's (a channel that stays at zero
    counts as decayed)."""
    end = d["t"][-1]
    whole = peak(d, name, 0, end)
    return whole < 1e-9 or peak(d, name, 0.75 * end, end) < fraction * whole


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


def zero_state(params, results):
    out = []
    for run, d in results:
        model = _model(params, run)
        sigma = max_real_part(model, run.thrust_n)
        if sigma < 0:
            u_trim = trim_forward(model, run.thrust_n).speed_mps
            u = d["u"]
            overshoot = u.max() / u_trim - 1
            ok = (overshoot < 0.01 and np.max(np.maximum.accumulate(u) - u) < 0.01 * u_trim
                  and abs(u[-1] - u_trim) < 0.01 * u_trim and all(decays(d, n, 0.25) for n in ("w", "q", "lx")))
            out.append(Check("C3", bool(ok), f"{run.label}: stable trim (max Re {sigma:.3g}); u -> {u[-1]:.4g} m/s "
                                             f"(trim {u_trim:.4g}), overshoot {100 * overshoot:.2f} %; w, q, lx decay"))
        else:
            ok = all(diverges(d, n) for n in ("w", "q", "lx"))
            out.append(Check("C4", bool(ok), f"{run.label}: unstable trim (max Re {sigma:.3g}); w, q, lx diverge: "
                                             f"{ok}"))
    return out


def coupling(params, results):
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
            sigma = max_real_part(_model(params, run), run.thrust_n)
            if sigma < 0:
                settled = all(decays(d, n) for n in ("w", "q", "lx", "p", "ly", "v", "r"))
                ok &= settled
                notes.append(f"stable trim: everything decays ({settled})")
            else:
                grow = all(diverges(d, n) for n in ("w", "q", "lx"))
                ok &= grow
                notes.append(f"unstable trim: w, q, lx diverge ({grow})")
            out.append(Check("C5", bool(ok), f"{group}, {run.label}: " + "; ".join(notes)))
    return out


def _verdicts(params, group_runs):
    """Per run: (linear stable, time-domain verdict agreeing with it)."""
    out = []
    for run, d in group_runs:
        stable = max_real_part(_model(params, run), run.thrust_n) < 0
        agrees = all(decays(d, n) for n in ("w", "q", "lx")) if stable else all(diverges(d, n) for n in ("w", "q",
                                                                                                         "lx"))
        out.append((stable, agrees))
    return out


def _groups(results, key):
    groups = {}
    for run, d in results:
        groups.setdefault(run.group, []).append((run, d))
    return {g: sorted(rs, key=lambda r: r[0].changes[key]) for g, rs in groups.items()}


def sling(params, results):
    out = []
    for group, runs in _groups(results, "sling_length_m").items():
        lengths = [r.changes["sling_length_m"] for r, _ in runs]
        verdicts = _verdicts(params, runs)
        same = len({s for s, _ in verdicts}) == 1 and all(a for _, a in verdicts)
        out.append(Check("C6", same, f"{group}: {'stable' if verdicts[0][0] else 'unstable'} for every l "
                                     f"({_fmt(lengths)} m), time responses agreeing: {same}"))
        swing = [dominant_period(d, "lx", SWING_BAND_HZ) for _, d in runs]
        amp = [peak(d, "lx", 0, d["t"][-1]) for _, d in runs]
        hull = [hull_period(d) for _, d in runs]
        spread = max(hull) / min(hull) - 1
        ok = bool(np.all(np.diff(swing) > 0) and np.all(np.diff(amp) > 0) and spread < 0.05)
        out.append(Check("C7", ok, f"{group}: swing period {_fmt(swing)} s and lx amplitude {_fmt(amp)} m grow "
                                   f"with l; hull period {_fmt(hull)} s (spread {100 * spread:.1f} %)"))
    return out


def mass(params, results):
    out = []
    for group, runs in _groups(results, "nacelle_mass_kg").items():
        masses = [r.changes["nacelle_mass_kg"] for r, _ in runs]
        sigma = [max_real_part(_model(params, r), r.thrust_n) for r, _ in runs]
        ok = bool(np.all(np.diff(sigma) < 0))
        lightest, heaviest = runs[0][1], runs[-1][1]
        notes = []
        if sigma[0] > 0:
            grows = peak(lightest, "w", 100, lightest["t"][-1]) > 3 * peak(lightest, "w", 20, 40)
            ok &= grows
            notes.append(f"{masses[0]:g} kg grows ({grows})")
        if sigma[-1] < 0:
            end = heaviest["t"][-1]
            converges = peak(heaviest, "w", 0.75 * end, end) < 0.05 * peak(heaviest, "w", 0, 0.25 * end)
            ok &= converges
            notes.append(f"{masses[-1]:g} kg converges ({converges})")
        out.append(Check("C8", bool(ok), f"{group}: max Re at trim {_fmt(sigma)} 1/s falls with mL "
                                         f"({_fmt(masses)} kg); " + ", ".join(notes)))
        hull = [hull_period(d) for _, d in runs]
        out.append(Check("C9", bool(np.all(np.diff(hull) < 0)), f"{group}: hull-mode period {_fmt(hull)} s: the "
                                                                f"natural frequency rises with mL"))
    return out


EVALUATORS = {"zero-input": zero_input, "zero-state": zero_state, "coupling": coupling, "sling": sling,
              "mass": mass}


def evaluate(case_name, params, results):
    """The §15 checks of a case on its results [(run, data)] (runs that faulted are left out)."""
    ok = [(r, d) for r, d in results if "fault" not in d]
    return EVALUATORS[case_name](params, ok)
