"""Benchmark: the slosh analog's RK4 step rate against the same model's bare mj_step.

Both rates are measured in this one run on the same compiled model: first with
sloshsim's passive callback installed (the real analog), then with no callback
at all (MuJoCo alone, the mass merely resting on its joints).  The ratio is
the figure of merit (issue #3 asks for >= 0.15).

    PYTHONPATH=. python scripts/bench_analog.py [--steps N] [--repeats R]
"""

from __future__ import annotations

import argparse
import time

import mujoco

from sloshsim import BauerModel, CylindricalTank, Harmonic, _passive, analog


def _rate(m, d, steps: int, repeats: int) -> float:
    best = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, steps)
        best = max(best, steps / (time.perf_counter() - t0))
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000, help="steps per timing (default 20000)")
    ap.add_argument("--repeats", type=int, default=5, help="timings per rate; the best is kept (default 5)")
    args = ap.parse_args(argv)

    tank = CylindricalTank(radius=0.15, fill_height=0.3)
    model = BauerModel.from_tank(tank, alpha=2 / 3, gamma=0.01, C=1.8)
    sim = analog.build(model, Harmonic.from_ratio(model, 0.85, 0.005), tank=tank)
    m, d = sim.model, sim.data

    sim.reset("swirl+")
    with _passive.installed():
        slosh = _rate(m, d, args.steps, args.repeats)
    sim.reset("swirl+")
    assert mujoco.get_mjcb_passive() is None, "a passive callback is installed: the bare rate would be wrong"
    bare = _rate(m, d, args.steps, args.repeats)

    print(f"model: nq={m.nq} nv={m.nv} integrator=RK4 timestep={m.opt.timestep:.3e} s")
    print(f"slosh analog (callback)   : {slosh:12.0f} steps/s  ({1e6 / slosh:6.2f} us/step)")
    print(f"bare mj_step (no callback): {bare:12.0f} steps/s  ({1e6 / bare:6.2f} us/step)")
    print(f"ratio slosh / bare        : {slosh / bare:.3f}  (target >= 0.15)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
