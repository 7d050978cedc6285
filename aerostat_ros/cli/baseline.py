"""`aerostat_baseline`: integrate the paper's baseline case (docs/model.md §15 C3, a 50 N forward thrust step)
and print a short summary.  With --params/--preset it runs the same case for another aerostat."""

import argparse
import math
import sys
import time

import numpy as np

from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.errors import ModelFault
from aerostat_ros.model.integrate import simulate
from aerostat_ros.model.linear import modes, trim_forward
from aerostat_ros.model.params import ParameterError, load_params, preset
from aerostat_ros.model.state import W


def main(argv=None):
    ap = argparse.ArgumentParser(prog="aerostat_baseline", description=__doc__)
    src = ap.add_mutually_exclusive_group()
    src.add_argument("--preset", default="demo_15m", help="parameter preset (demo_15m, stratospheric)")
    src.add_argument("--params", help="YAML parameter file")
    ap.add_argument("--thrust", type=float, default=50.0, help="forward thrust X_T, N (default 50)")
    ap.add_argument("--duration", type=float, default=200.0, help="simulated time, s (default 200)")
    args = ap.parse_args(argv)
    try:
        params = load_params(args.params) if args.params else preset(args.preset)
    except (ParameterError, OSError) as exc:
        print(f"aerostat_baseline: {exc}", file=sys.stderr)
        return 2
    if not (args.duration > 0 and math.isfinite(args.duration)):
        print("aerostat_baseline: --duration must be > 0", file=sys.stderr)
        return 2
    if not math.isfinite(args.thrust):
        print("aerostat_baseline: --thrust must be finite", file=sys.stderr)
        return 2
    model = Model(params)
    start = time.perf_counter()
    try:
        res = simulate(model, inputs=[args.thrust, 0, 0, 0, 0, 0], duration_s=args.duration, dt=0.01)
        trim = trim_forward(model, args.thrust)
    except (ModelFault, RuntimeError) as exc:
        print(f"aerostat_baseline: the run stopped: {exc}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - start
    d = params.derived
    print(f"aerostat baseline: X_T = {args.thrust:g} N step, {args.duration:g} s, RK4 dt = 0.01 s "
          f"({wall:.2f} s wall incl. compile)")
    print(f"  hull: a = {params.hull_semi_axis_a_m:.2f} m, c = {params.hull_semi_axis_c_m:.2f} m, "
          f"rho = {d.density_kgpm3:.4f} kg/m^3, mB = {d.main_body_mass_kg:.1f} kg, "
          f"mL = {params.nacelle_mass_kg:.1f} kg, l = {params.sling_length_m:g} m")
    print(f"  final u = {res['u'][-1]:.4f} m/s (trim {trim.speed_mps:.4f} m/s), "
          f"overshoot {100 * (res['u'].max() / trim.speed_mps - 1):.3f} %")
    late = res.window(0.75 * args.duration, args.duration)
    print(f"  pitch at trim {np.degrees(trim.pitch_rad):.4f} deg; late-window peaks: "
          f"|w| {np.abs(res['w'][late] - trim.state[W]).max():.2e} m/s, |q| {np.abs(res['q'][late]).max():.2e} rad/s, "
          f"|lx| {np.abs(res['lx'][late]).max():.2e} m")
    print(f"  sling tension {res['tension'].min():.1f} .. {res['tension'].max():.1f} N")
    print("  modes at trim:")
    for m in modes(model, trim.state, trim.wrench):
        period = f"{m.period_s:7.2f} s" if np.isfinite(m.period_s) else "      - "
        print(f"    {m.name:32s} lambda = {m.eigenvalue.real:+.4f}{m.eigenvalue.imag:+.4f}j  "
              f"period {period}  damping {m.damping_ratio:+.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
