"""Benchmark of the thrust allocation library (a benchmark, not a test): prints figures, ends with one JSON line.

  pinv_allocations_per_s           PseudoInverseAllocator.allocate (docs/model.md §9.2, no limits), random requests
  constrained_allocations_per_s    ConstrainedAllocator.allocate at the physics step (dt = 5 ms, tilt-rate limit
                                   on) on a controller-like request sequence: a random walk of wrenches inside
                                   the thrusters' reach, so most calls are feasible and some saturate
  constrained_saturated_per_s      the same allocator on requests well beyond the thrusters' reach (every call
                                   runs the projected-gradient step)
  slsqp_allocations_per_s          scipy SLSQP on the same constrained problem (disk and sector constraints), the
                                   general-solver alternative the library was measured against
"""

import json
import time

import numpy as np
from scipy.optimize import minimize

from aerostat_ros.model.allocation import ConstrainedAllocator, PseudoInverseAllocator
from aerostat_ros.model.params import preset

DT_S = 0.005


def rate(fn, requests, min_time_s=1.0):
    fn(requests[0])                    # compilation (cached on disk after the first run)
    n, t0 = 0, time.perf_counter()
    while True:
        for tau in requests:
            fn(tau)
        n += len(requests)
        elapsed = time.perf_counter() - t0
        if elapsed >= min_time_s:
            return n / elapsed


def controller_like_requests(rng, n, arm_m, f_max):
    scale = np.array([1, 1, 1, arm_m, arm_m, arm_m]) * 0.6 * f_max
    walk = np.cumsum(rng.normal(0.0, 0.002, (n, 6)), axis=0)
    return np.tanh(walk) * scale


def slsqp_allocator(alloc: ConstrainedAllocator):
    b, q, f_max = alloc.B, alloc.Q, alloc.thrust_max_n
    half = alloc.tilt_rate_limit_radps * DT_S
    state = {"u": np.zeros(8)}

    def allocate(tau):
        prev = np.arctan2(state["u"][1::2], state["u"][0::2])
        cons = [{"type": "ineq", "fun": lambda u: f_max ** 2 - u[0::2] ** 2 - u[1::2] ** 2}]
        for sgn in (1, -1):
            edge = prev + sgn * half
            nx, ny = -np.sin(edge) * sgn, np.cos(edge) * sgn
            cons.append({"type": "ineq", "fun": lambda u, nx=nx, ny=ny: -(nx * u[0::2] + ny * u[1::2])})
        res = minimize(lambda u: float(np.sum(q * (b @ u - tau) ** 2) + 1e-9 * u @ u), state["u"],
                       constraints=cons, method="SLSQP", options={"ftol": 1e-12, "maxiter": 200})
        state["u"] = res.x
        return res.x

    return allocate


def main():
    params = preset("demo_15m")
    arm, f_max = params.derived.thruster_arm_m, params.thrust_max_n
    rng = np.random.default_rng(7)
    requests = controller_like_requests(rng, 2000, arm, f_max)
    beyond = rng.normal(0.0, 3.0 * f_max, (500, 6)) * np.array([1, 1, 1, arm, arm, arm])

    pinv = PseudoInverseAllocator(params)
    pinv_rate = rate(pinv.allocate, requests)

    ca = ConstrainedAllocator(params)
    feasible = sum(ca.allocate(t, DT_S).feasible for t in requests)
    ca.reset()
    constrained_rate = rate(lambda t: ca.allocate(t, DT_S), requests)
    ca.reset()
    iterations = [ca.allocate(t, DT_S).iterations for t in beyond]
    ca.reset()
    saturated_rate = rate(lambda t: ca.allocate(t, DT_S), beyond)

    slsqp = slsqp_allocator(ConstrainedAllocator(params))
    slsqp_rate = rate(slsqp, requests[:200], min_time_s=2.0)

    print(f"pseudo-inverse (§9.2, no limits):        {pinv_rate:10,.0f} allocations/s")
    print(f"constrained, controller-like requests:   {constrained_rate:10,.0f} allocations/s (target >= 5,000); "
          f"{feasible} of {len(requests)} met exactly")
    print(f"constrained, requests beyond reach:      {saturated_rate:10,.0f} allocations/s; "
          f"projected-gradient iterations median {int(np.median(iterations))}, max {max(iterations)}")
    print(f"scipy SLSQP on the same problem:         {slsqp_rate:10,.0f} allocations/s")
    print(json.dumps({
        "pinv_allocations_per_s": round(pinv_rate),
        "constrained_allocations_per_s": round(constrained_rate),
        "constrained_feasible_fraction": round(feasible / len(requests), 3),
        "constrained_saturated_per_s": round(saturated_rate),
        "slsqp_allocations_per_s": round(slsqp_rate),
        "dt_s": DT_S,
        "tilt_rate_limit_radps": params.tilt_rate_limit_radps,
        "max_iterations_beyond_reach": int(max(iterations)),
        "thrust_max_n": f_max,
        "arm_m": arm,
        "requests": len(requests),
    }))


if __name__ == "__main__":
    main()
