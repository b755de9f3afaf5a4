"""The local process pool (sloshsim._pool): it starts from a plain script without a
``__main__`` guard, returns results in the tasks' order and leaves a user's executor alone."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from concurrent.futures import ThreadPoolExecutor
from functools import partial

import pytest

from sloshsim._pool import check_executor, run_tasks

# A user's script as they write it: no `if __name__ == "__main__":`.  Workers of the
# standard library's spawn pool re-run it (each would start a pool again: BrokenProcessPool).
PLAIN_SCRIPT = """
import json
import sloshsim

tank = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)
model = sloshsim.BauerModel.from_tank(tank, alpha=2 / 3, gamma=0.01)
print("script body ran")  # once: workers must not run it
pooled = sloshsim.regime_map(model, [0.001, 0.002], [0.8, 0.85], margin=0.005, workers=2)
serial = sloshsim.regime_map(model, [0.001, 0.002], [0.8, 0.85], margin=0.005, workers=1)
sw2 = sloshsim.sweep.frequency_sweep(model, [0.8, 0.9, 1.1, 1.2], 0.005, duration_periods=25, periods=5, workers=2)
sw1 = sloshsim.sweep.frequency_sweep(model, [0.8, 0.9, 1.1, 1.2], 0.005, duration_periods=25, periods=5, workers=1)
print(json.dumps({
    "map": [pooled.labels.tolist(), [list(map(list, p)) for p in pooled.planar_stable]],
    "map_serial": [serial.labels.tolist(), [list(map(list, p)) for p in serial.planar_stable]],
    "sweep": sw2.eta.tolist(),
    "sweep_serial": sw1.eta.tolist(),
}))
"""


@pytest.mark.slow
def test_regime_map_and_sweep_pools_start_from_a_plain_script(tmp_path):
    script = tmp_path / "script.py"
    script.write_text(textwrap.dedent(PLAIN_SCRIPT))
    env = {**os.environ, "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "BrokenProcessPool" not in done.stderr
    lines = done.stdout.splitlines()
    assert lines.count("script body ran") == 1, done.stdout
    out = json.loads(lines[-1])
    # The pool's results, in the tasks' order, are the serial ones to the last digit.
    assert out["map"] == out["map_serial"]
    assert out["sweep"] == out["sweep_serial"]
    assert len(out["map"][1]) == 2 and len(out["sweep"]) == 4


def _square(x: int) -> int:
    return x * x


def _fail_at(x: int, bad: int) -> int:
    if x == bad:
        raise ValueError(f"task {x} failed")
    return x


def test_results_come_in_the_tasks_order_whatever_the_order_handed_out():
    tasks = [partial(_square, k) for k in range(7)]
    with ThreadPoolExecutor(2) as ex:
        assert run_tasks(tasks, executor=ex, order=[6, 5, 4, 3, 2, 1, 0]) == [k * k for k in range(7)]
    assert run_tasks(tasks, workers=1) == [k * k for k in range(7)]


def test_a_users_executor_runs_every_task_even_a_single_one():
    submitted = []

    class Recording(ThreadPoolExecutor):
        def submit(self, fn, /, *args, **kwargs):
            submitted.append(fn)
            return super().submit(fn, *args, **kwargs)

    with Recording(1) as ex:
        assert run_tasks([partial(_square, 3)], executor=ex, workers=1) == [9]
    assert len(submitted) == 1


def test_a_failing_task_raises_its_own_error():
    with ThreadPoolExecutor(2) as ex, pytest.raises(ValueError, match="task 2 failed"):
        run_tasks([partial(_fail_at, k, 2) for k in range(5)], executor=ex)


def test_the_local_pool_runs_in_processes_and_raises_a_workers_error():
    assert run_tasks([partial(_square, k) for k in range(4)], workers=2) == [0, 1, 4, 9]
    with pytest.raises(ValueError, match="task 1 failed"):
        run_tasks([partial(_fail_at, k, 1) for k in range(3)], workers=2)


def test_an_executor_without_submit_is_refused_by_name():
    with pytest.raises(ValueError, match=r"executor must be a concurrent.futures.Executor \(got str\)"):
        check_executor("pool")


def test_an_order_that_is_not_a_permutation_is_refused():
    tasks = [partial(_square, k) for k in range(3)]
    with pytest.raises(ValueError, match=r"order must be a permutation of the 3 task indices \(got \[0, 0, 1\]\)"):
        run_tasks(tasks, workers=2, order=[0, 0, 1])


def test_an_interrupt_stops_the_local_pools_workers(monkeypatch):
    """Ctrl-C while waiting: the reused workers are stopped, so that the next call does not wait
    behind tasks nobody will see; a task's own error leaves the pool as it is."""
    from concurrent.futures import Future

    from sloshsim import _pool

    class Interrupted(Future):
        def result(self, timeout=None):
            raise KeyboardInterrupt

    class Fake:
        def __init__(self):
            self.shutdowns = []

        def submit(self, fn):
            return Interrupted()

        def shutdown(self, wait=True, kill_workers=False):
            self.shutdowns.append((wait, kill_workers))

    fake = Fake()
    monkeypatch.setattr(_pool, "local_executor", lambda workers: fake)
    with pytest.raises(KeyboardInterrupt):
        run_tasks([partial(_square, k) for k in range(3)], workers=2)
    assert fake.shutdowns == [(False, True)]
    with ThreadPoolExecutor(2) as ex, pytest.raises(KeyboardInterrupt):  # a user's executor is theirs
        run_tasks([partial(_square, k) for k in range(3)], executor=_Wrap(ex))


class _Wrap:
    """A user's executor whose futures are interrupted while waited for."""

    def __init__(self, ex):
        self.ex = ex

    def submit(self, fn):
        from concurrent.futures import Future

        class F(Future):
            def result(self, timeout=None):
                raise KeyboardInterrupt

        return F()

    def shutdown(self, *a, **k):  # pragma: no cover - must not be called
        raise AssertionError("a user's executor was shut down")
