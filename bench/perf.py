"""``make perf``: the harness against its floor, measured side by side in one run.

The floor of an episode is what any implementation must pay: the same number of
``mj_step(m, d, nstep)`` calls and the same number of Pinocchio regressor calls, in a bare
Python loop with nothing else. The ratio harness / floor is the harness's overhead; the
real-time factor is simulated time / wall time.
"""

from __future__ import annotations

import time
from typing import Any

import mujoco
import numpy as np

import controllers  # noqa: F401
from bench.harness import make_controller, run_episode
from bench.scenarios import get_scenario
from bench.timing import substeps
from controllers.model import PinocchioModel

#: issue 2's target for the harness / floor ratio
TARGET = 2.0


def _count_pin_calls(cfg: dict[str, Any], controller: str) -> float:
    """Pinocchio regressor calls per control step of a short run (instrumented)."""
    calls = [0]
    orig = PinocchioModel.__dict__["_reg"]
    reg = orig.__func__

    def counted(*a: Any) -> Any:
        calls[0] += 1
        return reg(*a)

    PinocchioModel._reg = staticmethod(counted)  # type: ignore[assignment]
    try:
        short = dict(cfg, duration=0.2)
        ep = run_episode(short, controller)
    finally:
        PinocchioModel._reg = orig  # type: ignore[assignment]
    return calls[0] / len(ep.t)


def floor_time(cfg: dict[str, Any], controller: str, pin_calls: int) -> float:
    """Wall time of the bare loop: batched mj_step + the same Pinocchio calls."""
    import pinocchio as pin

    ctrl = make_controller(controller, cfg)
    from bench.robots import get_robot

    plant = get_robot(cfg["robot"]).plant(cfg)
    m, d = plant.model, mujoco.MjData(plant.model)
    pm = ctrl.model.pmodel  # type: ignore[attr-defined]
    pdat = pm.createData()
    nstep = substeps(cfg["control_period"], cfg["physics_dt"])
    N = round(cfg["duration"] / cfg["control_period"])
    q, v, a = np.full(pm.nq, 0.3), np.full(pm.nv, 0.1), np.full(pm.nv, 0.2)
    reg = pin.computeJointTorqueRegressor
    step = mujoco.mj_step
    t0 = time.perf_counter()
    for _ in range(N):
        for _ in range(pin_calls):
            reg(pm, pdat, q, v, a)
        step(m, d, nstep)
    return time.perf_counter() - t0


def measure(scenario: str, controller: str, overrides: dict[str, Any], repeat: int) -> dict:
    """Best-of-``repeat`` harness and floor times of one episode."""
    cfg = get_scenario(scenario).effective(overrides)
    calls = _count_pin_calls(cfg, controller)
    run_episode(cfg, controller)  # warm-up
    floor_time(cfg, controller, round(calls))
    # interleaved, so that a burst of load on the machine hits both sides alike
    hs, fs = [], []
    for _ in range(repeat):
        hs.append(run_episode(cfg, controller).wall_time_s)
        fs.append(floor_time(cfg, controller, round(calls)))
    th, tf = min(hs), min(fs)
    return {"scenario": scenario, "controller": controller, "Ts": cfg["control_period"],
            "pin_calls": calls, "harness_s": th, "floor_s": tf, "ratio": th / tf,
            "rtf": cfg["duration"] / th}


def perf_command(args: Any) -> int:
    """Print harness vs floor for the headline episodes."""
    cases = [
        ("rt-equivalent", "kelly", {"control_period": 0.008}),
        ("rt-motor", "slotine_li", {"control_period": 0.008}),
        ("rt-equivalent", "kelly", {}),
        ("rt-equivalent", "slotine_li", {}),
    ]
    print(f"{'episode':44s} {'Ts [ms]':>7s} {'pin/step':>8s} {'harness [ms]':>12s} "
          f"{'floor [ms]':>10s} {'ratio':>6s} {'real-time x':>11s}  target ratio <= {TARGET:g}")
    for sc, c, ov in cases:
        r = measure(sc, c, ov, args.repeat)
        print(f"{sc + ' / ' + c:44s} {1e3 * r['Ts']:7.0f} {r['pin_calls']:8.1f} "
              f"{1e3 * r['harness_s']:12.2f} {1e3 * r['floor_s']:10.2f} {r['ratio']:6.2f} "
              f"{r['rtf']:11.1f}  {'met' if r['ratio'] <= TARGET else 'missed'}")
    return 0
