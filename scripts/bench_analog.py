"""Benchmark: the slosh analog's speed — Python callback, compiled plugin, the user's path, threaded batches, the reference ODE.

All rates come from this one run, on one model (C = 1.8, the default tank),
interleaved so that a change of the machine's load hits them alike (the best of
``--repeats`` is kept):

* bare RK4 ``mj_step`` of the same compiled model with no slosh physics at all;
* the Python passive callback (the readable reference);
* the compiled engine plugin (target: at least 0.6 × bare);
* the user's path, side by side (bare ``mj_step`` and the plugin's ``mj_step``
  measured again with it): ``Simulation.run`` at its default sampling with the
  plugin (target: at least 0.75 × bare), a planned move (a minimum-jerk path
  through a ZVD shaper: a Move of piecewise polynomials) run the same way
  (target: at least 0.6 × bare), and a batch of 64 such moves through
  ``simulate_batch`` on 1 and on 2 threads (target: 2 threads at least 1.6 × 1
  thread);
* a 64-member batch (frequencies 0.85 … 1.15 ω_s) the same way (the same target);
* the general callback (two prescribed tanks, a tank on a free cart), the plugin
  on the same models and their ``run_all`` at its default sampling, against their
  own bare ``mj_step`` (no target);
* the reference ODE (scipy DOP853) for the same simulated time, at the tolerance
  that matches the analog's accuracy (1e-4 and 1e-7 relative): which engine to
  pick for what (no target).

    python scripts/bench_analog.py [--steps N] [--repeats R] [--members M] [--accuracy]

The default run takes under a minute on an idle 2-core machine.  It ends with
``targets: all met`` or ``targets: NOT all met``, and the exit status is 1 if a
target is not met.  With ``--accuracy`` it also
prints the cross-engine accuracy figures quoted in docs/analog.md (MuJoCo at its
default timestep against the reference ODE at rtol 1e-12).
"""

from __future__ import annotations

import argparse
import math
import os
import time

import mujoco
import numpy as np

from sloshsim import BauerModel, CylindricalTank, Harmonic, _passive, analog, reference
from sloshsim.plan import Move, min_jerk, shaper

#: The Python callback must step at least this fraction of bare mj_step's rate.
TARGET_RATIO = 0.15
#: The compiled plugin must step at least this fraction of bare mj_step's rate.
TARGET_COMPILED = 0.6
#: A batch on 2 threads must be at least this much faster than on 1.
TARGET_THREADS = 1.6
#: Simulation.run at its default sampling (the compiled plugin) against bare mj_step.
TARGET_RUN = 0.75
#: A planned move run in MuJoCo (Simulation.run, default sampling) against bare mj_step.
TARGET_MOVE = 0.6


def verdict(value: float, target: float) -> str:
    return f"target >= {target}: {'met' if value >= target else 'NOT met'}"


def run_steps(t_eval: np.ndarray, dt_max: float) -> int:
    """The steps a run takes through ``t_eval`` (each gap in ⌈gap/dt_max⌉ equal steps, as run_all)."""
    gaps = np.diff(np.asarray(t_eval, dtype=float))
    return int(sum(max(1, math.ceil(g / dt_max * (1.0 - 1e-12))) for g in gaps if g > 0.0))


def planned_move(model: BauerModel, duration: float) -> Move:
    """A planned move as the planner gives it: a 0.3 m minimum-jerk path through a ZVD input
    shaper (a Move whose functions are piecewise polynomials: five pieces)."""
    return shaper(model, "zvd").apply(min_jerk(0.3, duration))


def user_rates(model, tank, ex, steps: int, repeats: int) -> tuple:
    """(bare, raw compiled, run() of ``ex``, run() of a planned move) steps/s, interleaved, best of ``repeats``.

    bare: RK4 mj_step of the tank's model without slosh physics; raw compiled: mj_step
    of the model with the plugin; the runs are what a user calls, ``sim.run(duration)``
    at the default sampling with the compiled plugin (build excluded), their steps
    counted as run_all takes them.  The planned move lasts most of its run (its
    polynomials are what the plugin evaluates at every step).
    """
    bare_sim = analog.build(model, ex, tank=tank, callback="python")
    sim = analog.build(model, ex, tank=tank, callback="compiled")
    duration = steps * sim.timestep
    move = planned_move(model, max(0.5, 0.6 * duration))
    moving = analog.build(model, move, tank=tank, callback="compiled")
    assert moving.callback == "compiled"

    def run_rate(s) -> float:
        t0 = time.perf_counter()
        tr = s.run(duration, initial="swirl+")
        return run_steps(tr.t, s.timestep) / (time.perf_counter() - t0)

    best = [0.0, 0.0, 0.0, 0.0]
    for _ in range(repeats):
        bare_sim.reset("swirl+")
        assert mujoco.get_mjcb_passive() is None, "a passive callback is installed: the bare rate would be wrong"
        sim.reset("swirl+")
        got = [_rate(bare_sim.model, bare_sim.data, steps), _rate(sim.model, sim.data, steps)]
        got += [run_rate(sim), run_rate(moving)]
        best = [max(x, y) for x, y in zip(best, got)]
    return tuple(best)


def run_all_rate(sim, steps: int, repeats: int) -> float:
    """Steps/s of ``sim.run_all`` over ``steps`` steps at its default sampling (several tanks, a vehicle)."""
    duration = steps * sim.timestep
    best = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        runs = sim.run_all(duration, initial="swirl+")
        wall = time.perf_counter() - t0
        best = max(best, run_steps(next(iter(runs.values())).t, sim.timestep) / wall)
    return best


def move_batch_rates(model, tank, members: int, repeats: int):
    """(members × steps)/s of a batch of planned moves on 1 and on 2 threads, and one member's steps."""
    moves = [planned_move(model, T) for T in np.linspace(0.8, 1.6, members)]
    return _thread_rates(model, tank, moves, 2.5, repeats)


def rotary_state(model: BauerModel, nu: float = 1.005, forcing: float = 0.005) -> np.ndarray:
    """A state on the stable rotary orbit at (ν, f), at a forcing phase of zero (as in tests/test_analog.py):
    the exact orbit shot from the harmonic-balance nonplanar solution."""
    from sloshsim import response
    from sloshsim.periodic import shoot, state_from_amplitudes

    hb = response.nonplanar(model, nu, forcing).solution(0, 0)
    return shoot(model, nu, forcing, state_from_amplitudes(model, nu, hb), harmonic_balance=hb).state0


def accuracy(model: BauerModel, tank: CylindricalTank) -> None:
    """Print MuJoCo-vs-reference errors for the accuracy cases of docs/analog.md §5."""
    cases = [
        ("planar  nu=0.85 ", model, 0.85, "perturbed"),
        ("rotary  nu=1.005", model, 1.005, rotary_state(model)),
        ("C=2.0   nu=0.85 ", model.replace(C=2.0), 0.85, "perturbed"),
    ]
    for label, bm, nu, start in cases:
        ex = Harmonic.from_ratio(bm, nu, 0.005)
        duration = 40 * ex.period
        ref = reference.simulate(bm, ex, duration, initial=start, rtol=1e-12, atol=1e-14)
        sim = analog.build(bm, ex, tank=tank)
        t0 = time.perf_counter()
        mj = sim.run(duration, t_eval=ref.t, initial=start)
        wall = time.perf_counter() - t0
        scale = np.max(np.abs(ref.eta))
        f_scale = np.max(np.abs(ref.force[:, :2]))
        print(
            f"{label}: max|eta|={scale:.4f}  eta err={np.max(np.abs(mj.eta - ref.eta)) / scale:.2e}  "
            f"zeta err={np.max(np.abs(mj.zeta - ref.zeta)) / scale:.2e}  "
            f"force err={np.max(np.abs(mj.force - ref.force)) / f_scale:.2e}  "
            f"residual={np.max(np.abs(sim.record.constraint_residual)) / bm.radius:.2e} a  "
            f"({wall:.2f} s for 40 periods)"
        )
    still = model.replace(gamma=0.0)
    sim = analog.build(still, None)
    mj = sim.run(100 * still.natural_period, initial=[0.3, 0.0, 0.0, 0.2 * still.omega])
    drift = np.max(np.abs(mj.energy - mj.energy[0])) / mj.energy[0]
    print(
        f"energy  gamma=0, start 0.3a, 100 periods: relative drift={drift:.2e}  "
        f"residual={np.max(np.abs(sim.record.constraint_residual)) / still.radius:.2e} a"
    )


CART = """
<mujoco model="cart">
  <worldbody>
    <body name="cart" pos="0 0 0.2">
      <joint name="cart_y" type="slide" axis="0 1 0"/>
      <geom type="box" size="0.4 0.3 0.05" mass="20" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>
"""


def rates(sim, steps: int, repeats: int, compiled=None) -> tuple:
    """(Python callback, bare, compiled) steps/s, interleaved, best of ``repeats``.

    ``sim`` runs the Python callback; ``compiled`` (optional) the plugin, on the
    same bodies (its model has the plugin instance, which bare stepping of
    ``sim``'s model does not).
    """
    m, d = sim.model, sim.data
    slosh = bare = fast = 0.0
    for _ in range(repeats):
        sim.reset("swirl+")
        with _passive.installed():
            slosh = max(slosh, _rate(m, d, steps))
        sim.reset("swirl+")
        assert mujoco.get_mjcb_passive() is None, "a passive callback is installed: the bare rate would be wrong"
        bare = max(bare, _rate(m, d, steps))
        if compiled is not None:
            compiled.reset("swirl+")
            fast = max(fast, _rate(compiled.model, compiled.data, steps))
    return slosh, bare, fast


def _rate(m, d, steps: int) -> float:
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, steps)
    return steps / (time.perf_counter() - t0)


def batch_rates(model, tank, members: int, periods: float, repeats: int):
    """(members × steps)/s of a batch on 1 and on 2 threads, and the steps of one member."""
    exs = [Harmonic.from_ratio(model, nu, 0.005) for nu in np.linspace(0.85, 1.15, members)]
    return _thread_rates(model, tank, exs, periods * exs[0].period, repeats)


def _thread_rates(model, tank, excitations, duration: float, repeats: int):
    """(members × steps)/s of ``simulate_batch`` over ``excitations`` on 1 and on 2 threads (best of
    ``repeats``), and one member's steps."""
    t_eval = np.linspace(0.0, duration, 11)  # few samples: the stepping is what is timed
    out: dict[int, float] = {}
    steps = 0
    for _ in range(repeats):
        for threads in (1, 2):
            t0 = time.perf_counter()
            runs = analog.simulate_batch(model, excitations, duration, threads=threads, t_eval=t_eval, tank=tank)
            wall = time.perf_counter() - t0
            steps = run_steps(t_eval, runs[0].meta["timestep"])
            out[threads] = max(out.get(threads, 0.0), len(excitations) * steps / wall)
    return out[1], out[2], steps


def reference_cost(model, duration: float, rtol: float) -> float:
    """Seconds of the reference ODE for ``duration`` of the planar case at ``rtol`` (few outputs)."""
    ex = Harmonic.from_ratio(model, 0.85, 0.005)
    t0 = time.perf_counter()
    reference.simulate(model, ex, duration, rtol=rtol, atol=rtol * 1e-2, t_eval=[0.0, duration])
    return time.perf_counter() - t0


def matched_error(model, rtol: float) -> float:
    """The reference's own error at ``rtol`` over 40 periods of the planar case (against rtol 1e-13)."""
    ex = Harmonic.from_ratio(model, 0.85, 0.005)
    duration = 40 * ex.period
    exact = reference.simulate(model, ex, duration, rtol=1e-13, atol=1e-15)
    run = reference.simulate(model, ex, duration, rtol=rtol, atol=rtol * 1e-2, t_eval=exact.t)
    return float(np.max(np.abs(run.eta - exact.eta)) / np.max(np.abs(exact.eta)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000, help="steps per timing (default 20000)")
    ap.add_argument("--repeats", type=int, default=5, help="timings per rate; the best is kept (default 5)")
    ap.add_argument("--members", type=int, default=64, help="members of the batch (default 64)")
    ap.add_argument("--periods", type=float, default=5.0, help="forcing periods the batch runs (default 5)")
    ap.add_argument("--accuracy", action="store_true", help="also print the cross-engine accuracy figures")
    args = ap.parse_args(argv)

    tank = CylindricalTank(radius=0.15, fill_height=0.3)
    model = BauerModel.from_tank(tank, alpha=2 / 3, gamma=0.01, C=1.8)
    ex = Harmonic.from_ratio(model, 0.85, 0.005)
    sim = analog.build(model, ex, tank=tank, callback="python")
    fast = analog.build(model, ex, tank=tank, callback="compiled")
    m = sim.model

    slosh, bare, compiled = rates(sim, args.steps, args.repeats, fast)
    print(f"model: nq={m.nq} nv={m.nv} integrator=RK4 timestep={m.opt.timestep:.3e} s; {os.cpu_count()} CPUs")
    print(f"slosh analog (callback)   : {slosh:12.1f} steps/s  ({1e6 / slosh:6.2f} us/step)")
    print(f"slosh analog (compiled)   : {compiled:12.1f} steps/s  ({1e6 / compiled:6.2f} us/step)")
    print(f"bare mj_step (no callback): {bare:12.1f} steps/s  ({1e6 / bare:6.2f} us/step)")
    ratio = slosh / bare
    ratio_c = compiled / bare
    ok = ratio >= TARGET_RATIO and ratio_c >= TARGET_COMPILED
    print(
        f"ratio slosh / bare        : {ratio:.3f}  (target >= {TARGET_RATIO}: "
        f"{'met' if ratio >= TARGET_RATIO else 'NOT met'})"
    )
    print(
        f"ratio compiled / bare     : {ratio_c:.3f}  (target >= {TARGET_COMPILED}: "
        f"{'met' if ratio_c >= TARGET_COMPILED else 'NOT met'}); compiled / callback {compiled / slosh:.1f}x"
    )
    # The user's path, side by side: its own bare mj_step and the plugin's raw mj_step measured
    # again, interleaved with the runs; then a batch of planned moves on 1 and on 2 threads.
    u_bare, u_raw, u_run, u_move = user_rates(model, tank, ex, args.steps, args.repeats)
    m_one, m_two, m_steps = move_batch_rates(model, tank, args.members, max(1, args.repeats // 2))
    r_run, r_move, m_speedup = u_run / u_bare, u_move / u_bare, m_two / m_one
    ok = ok and r_run >= TARGET_RUN and r_move >= TARGET_MOVE and m_speedup >= TARGET_THREADS
    print(
        f"user path (this run, side by side; best of {args.repeats}, the batches best of {max(1, args.repeats // 2)}):"
    )
    rows = [
        ("bare mj_step", u_bare, "1.000 x bare"),
        ("mj_step with the plugin", u_raw, f"{u_raw / u_bare:.3f} x bare"),
        (
            "sim.run(), default sampling",
            u_run,
            f"{r_run:.3f} x bare  ({verdict(r_run, TARGET_RUN)}); {u_run / u_raw:.3f} x plugin",
        ),
        ("planned move, sim.run()", u_move, f"{r_move:.3f} x bare  ({verdict(r_move, TARGET_MOVE)})"),
        (f"{args.members} planned moves, 1 thread", m_one, f"({m_steps} steps a move)"),
        (
            f"{args.members} planned moves, 2 threads",
            m_two,
            f"{m_speedup:.2f} x 1 thread  ({verdict(m_speedup, TARGET_THREADS)})",
        ),
    ]
    for label, rate, note in rows:
        print(f"  {label:30s}: {rate:10.0f} steps/s  {note}")
    one, two, member_steps = batch_rates(model, tank, args.members, args.periods, max(1, args.repeats // 2))
    speedup = two / one
    ok = ok and speedup >= TARGET_THREADS
    print(
        f"batch of {args.members} members x {member_steps} steps: 1 thread {one:10.0f} steps/s, "
        f"2 threads {two:10.0f} steps/s"
    )
    print(f"ratio batch 2 threads / 1 : {speedup:.2f}  ({verdict(speedup, TARGET_THREADS)})")
    # Which engine for what: the same simulated time, the reference at matched accuracy.
    sim_time = member_steps * fast.timestep
    mj_cost = member_steps / compiled
    for rtol in (1e-4, 1e-7):
        # The reference's error at rtol (the tolerance that gives an accuracy like 1e-4 or 1e-7).
        err = matched_error(model, rtol)
        ref = min(reference_cost(model, sim_time, rtol) for _ in range(max(1, args.repeats // 2)))
        print(
            f"reference ODE at rtol {rtol:.0e} (its error {err:.1e}): {sim_time:.2f} s simulated in "
            f"{ref * 1e3:7.1f} ms; compiled analog (error ~3e-9) {mj_cost * 1e3:7.1f} ms: "
            f"reference / compiled {ref / mj_cost:.2f}"
        )
    # The general callback (several tanks, vehicles), against each model's own bare mj_step.
    for label, other, fast_other in (
        (
            "two prescribed tanks",
            *[
                analog.build_many(
                    [
                        analog.Mount(model, "a_", excitation=ex, tank=tank),
                        analog.Mount(model, "b_", excitation=ex, tank=tank, pos=(1.0, 0.0, 0.0)),
                    ],
                    callback=cb,
                )
                for cb in ("python", "compiled")
            ],
        ),
        (
            "one tank on a free cart",
            *[
                analog.build_many([analog.Mount(model, "t_", target="cart", tank=tank)], vehicle=CART, callback=cb)
                for cb in ("python", "compiled")
            ],
        ),
    ):
        # The general Python callback is ~10x slower than bare: a fifth of the steps, keeping the run short.
        s_rate, b_rate, c_rate = rates(other, max(1, args.steps // 5), max(1, args.repeats // 2), fast_other)
        r_rate = run_all_rate(fast_other, args.steps, max(1, args.repeats // 2))
        print(
            f"general callback, {label:24s}: ratio {s_rate / b_rate:.3f} "
            f"({1e6 / s_rate:6.2f} against {1e6 / b_rate:6.2f} us/step); compiled {c_rate / b_rate:.3f}, "
            f"its run_all() {r_rate / b_rate:.3f}"
        )
    if args.accuracy:
        accuracy(model, tank)
    print(f"targets: {'all met' if ok else 'NOT all met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
