"""``make perf``: the harness against its floor, measured side by side in one run.

The floor of an episode is what any implementation must pay: the same ``mj_step(m, d, nstep)``
calls and the same number of Pinocchio regressor calls, in a bare Python loop with nothing else
but the input write. "The same calls" means the same states: the floor replays the episode's
recorded inputs open loop from its initial state, so the engine integrates the same trajectory
(checked: the replayed positions equal the recorded ones bit for bit), and Pinocchio is called
at the recorded states. A robot at rest is not a fair floor: MuJoCo's step costs ≈ 10 % less
there (for the RT robot 4.3 ms against 4.8 ms for the 375 steps of one 8-ms episode).

The ratio harness / floor is the harness's overhead; the real-time factor is simulated time /
wall time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import partial
from typing import Any

import mujoco
import numpy as np

import controllers  # noqa: F401
from bench.errors import OutOfRangeError
from bench.experiments.episode import make_controller, run_episode
from bench.experiments.scenarios import get_scenario
from bench.experiments.spec import RunSpec
from bench.sim.episode import Episode
from bench.sim.timing import substeps
from dynamics.model import PinocchioModel

#: the targets of the performance table (:func:`print_targets`): 8-ms harness / floor, 1-ms
#: single episode / floor, batched 1-ms episodes (B = 32) / floor, Monte Carlo 2 workers vs 1,
#: dask-local's extra time over processes [%] and at how many runs, linear scaling [%]
TARGET_8MS, TARGET_1MS, BATCHED_TARGET = 1.3, 2.5, 1.3
SPEEDUP_2, DASK_PCT, DASK_RUNS, LINEAR_PCT = 1.9, 10.0, 2560, 10.0


def _count_pin_calls(cfg: RunSpec, controller: str) -> float:
    """Pinocchio regressor calls per control step of a short run (instrumented)."""
    calls = [0]
    model: Any = make_controller(controller, cfg).model  # the run's (cached) model instance
    had = "_reg" in vars(model)
    reg = model._reg

    def counted(*a: Any) -> Any:
        calls[0] += 1
        return reg(*a)

    model._reg = counted
    try:
        short = cfg.with_duration(0.2)
        ep = run_episode(short, controller)
    finally:
        if had:
            model._reg = reg
        else:
            del model._reg
    return calls[0] / len(ep.t)


def regressor_cost(cfg: RunSpec, controller: str, calls: int = 2000) -> float:
    """Wall time of one Slotine-Li regressor ``Y(q, q̇, q̇_r, q̈_r)`` of the run's model [s]."""
    model = make_controller(controller, cfg).model
    rng = np.random.default_rng(0)
    xs = [rng.uniform(-1.0, 1.0, (4, model.n)) for _ in range(calls)]
    t0 = time.perf_counter()
    for q, qd, qr, qrd in xs:
        model.Y(q, qd, qr, qrd)
    return (time.perf_counter() - t0) / calls


@dataclass
class Floor:
    """The bare loop of one episode: its inputs and states, prepared off the clock.

    Args:
        cfg: the episode's validated configuration.
        controller: the controller's name (for its Pinocchio model).
        episode: the recorded harness episode to replay.
        pin_calls: Pinocchio regressor calls per control step.
    """

    cfg: RunSpec
    controller: str
    episode: Episode
    pin_calls: int

    def __post_init__(self) -> None:
        ep, cfg = self.episode, self.cfg
        self.plant = cfg.robot.built.plant()
        self.plant.use_integrator(cfg.timing.integrator)
        if self.plant.direct is None:
            raise TypeError(f"{cfg['robot']}: the floor replays plants whose input is d.ctrl")
        self.data = mujoco.MjData(self.plant.model)
        model: Any = make_controller(self.controller, cfg).model
        if not hasattr(model, "pmodel"):
            raise TypeError(f"{self.controller}: the floor needs a Pinocchio model")
        self.pmodel = model.pmodel
        self.pdata = self.pmodel.createData()
        self.nstep = substeps(cfg["control_period"], cfg["physics_dt"])
        tp = model.to_pin if isinstance(model, PinocchioModel) else model.to_pin_q
        qdd: np.ndarray = np.gradient(ep.qd, cfg["control_period"], axis=0)
        # one row per sample, as lists (the cheapest indexing in the loop)
        self.u = list(ep.u)
        self.q = [np.ascontiguousarray(tp(x)) for x in ep.q]
        self.v = [np.ascontiguousarray(tp(x)) for x in ep.qd]
        self.a = [np.ascontiguousarray(tp(x)) for x in qdd]

    def run(self) -> float:
        """Wall time [s] of the bare loop: input write, Pinocchio calls, the period's physics
        (``mj_step(m, d, nstep)``, or the plant's own physics where it has one: RK4 with a
        corrected activation, :mod:`bench.sim.activation`)."""
        import pinocchio as pin

        d, ep = self.data, self.episode
        self.plant.reset(d, ep.q[0], ep.qd[0])
        reg, step = pin.computeJointTorqueRegressor, self.plant.physics(d, self.nstep)
        pm, pd, ctrl = self.pmodel, self.pdata, d.ctrl
        calls = range(self.pin_calls)
        t0 = time.perf_counter()
        for u, q, v, a in zip(self.u, self.q, self.v, self.a, strict=True):
            for _ in calls:
                reg(pm, pd, q, v, a)
            ctrl[:] = u
            step()
        return time.perf_counter() - t0

    def replays_episode(self) -> bool:
        """Whether the replay integrates the recorded trajectory exactly (qpos bit for bit)."""
        d, ep = self.data, self.episode
        self.plant.reset(d, ep.q[0], ep.qd[0])
        step = self.plant.physics(d, self.nstep)
        same = True
        for k, u in enumerate(self.u):
            same = same and bool(np.array_equal(d.qpos, ep.qpos[k]))
            d.ctrl[:] = u
            step()
        return same


def measure(scenario: str, controller: str, overrides: dict[str, Any], repeat: int) -> dict:
    """Best-of-``repeat`` harness and floor times of one episode."""
    cfg = get_scenario(scenario).effective(overrides, controller)
    calls = _count_pin_calls(cfg, controller)
    episode = run_episode(cfg, controller)  # also the warm-up
    if episode.diverged is not None:
        raise RuntimeError(f"{scenario}/{controller} diverged: {episode.diverged}")
    floor = Floor(cfg, controller, episode, round(calls))
    floor.run()  # warm-up
    # interleaved, so that a burst of load on the machine hits both sides alike
    hs, fs = [], []
    for _ in range(repeat):
        hs.append(run_episode(cfg, controller).wall_time_s)
        fs.append(floor.run())
    th, tf = min(hs), min(fs)
    return {"scenario": scenario, "controller": controller, "Ts": cfg["control_period"],
            "pin_calls": calls, "harness_s": th, "floor_s": tf, "ratio": th / tf,
            "rtf": cfg["duration"] / th, "replayed": floor.replays_episode()}


#: the RT robot's cases keep the 1-ms physics (and, where marked, 1-ms control) they were
#: measured at and the targets name: the chapter-3 scenarios themselves sample at 0.25 ms
#: (docs/convergence.md, "Chapter 3: the control sampling")
_MS1: dict[str, Any] = {"physics_dt": 0.001}
_RT1: dict[str, Any] = {"control_period": 0.001, "physics_dt": 0.001}

#: the harness episodes: (scenario, controller, overrides)
CASES: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("rt-equivalent", "kelly", {"control_period": 0.008, **_MS1}),
    ("rt-motor", "slotine_li", {"control_period": 0.008, **_MS1}),
    ("rt-equivalent", "kelly", {"control_period": 0.001, **_MS1}),
    ("rt-equivalent", "slotine_li", {"control_period": 0.001, **_MS1}),
    ("puma-nominal-8ms", "kelly", {}),
    ("puma-nominal-8ms", "slotine_li", {}),
    ("puma-nominal", "kelly", {}),
)


def perf_command(args: Any) -> int:
    """Print harness vs floor for the headline episodes, the batched loop, a study's
    throughput and scaling, then the table of targets (:func:`print_targets`)."""
    if args.repeat < 1:
        raise OutOfRangeError("--repeat", args.repeat, ">= 1")
    print(f"{'episode':44s} {'Ts [ms]':>7s} {'pin/step':>8s} {'harness [ms]':>12s} "
          f"{'floor [ms]':>10s} {'ratio':>6s} {'real-time x':>11s}  target ratio (8 ms <= "
          f"{TARGET_8MS:g}, 1 ms <= {TARGET_1MS:g})")
    single: dict[tuple[str, str, int], float] = {}  # by (scenario, controller, Ts [ms])
    for sc, c, ov in CASES:
        r = measure(sc, c, ov, args.repeat)
        single[sc, c, round(1e3 * r["Ts"])] = r["ratio"]
        target = TARGET_8MS if r["Ts"] >= 0.008 else TARGET_1MS
        note = "" if r["replayed"] else "  (floor did not replay the episode exactly)"
        print(f"{sc + ' / ' + c:44s} {1e3 * r['Ts']:7.0f} {r['pin_calls']:8.1f} "
              f"{1e3 * r['harness_s']:12.2f} {1e3 * r['floor_s']:10.2f} {r['ratio']:6.2f} "
              f"{r['rtf']:11.1f}  {'met' if r['ratio'] <= target else 'missed'}{note}")
    print("\nSlotine-Li regressor Y(q, q̇, q̇_r, q̈_r), one call:")
    from bench.experiments.scenarios import SCENARIOS

    for sc in ("rt-equivalent", "puma-nominal", "panda-nominal"):
        if sc not in SCENARIOS:  # the Panda needs the optional extra "arms"
            continue
        cfg = get_scenario(sc).effective({}, "slotine_li")
        n = make_controller("slotine_li", cfg).model
        print(f"  {sc:24s} {n.n} joints, {n.p:2d} parameters: "
              f"{1e6 * regressor_cost(cfg, 'slotine_li'):6.1f} µs")
    batched = _batched(args.repeat)
    mc = _throughput()
    scale = _scaling()
    print_targets(single, batched, mc, scale)
    return 0


#: the 1-ms episodes of the batched measurement: (label, scenario, controller, overrides);
#: 1 s long (not the scenario's 3 s) to keep ``make perf`` short: a batch's fixed cost (setups,
#: ``MjData``, the thread pool) then weighs three times more against the floor, a reading that
#: only makes the ratio worse
BATCH_CASES: tuple[tuple[str, str, str, dict[str, Any]], ...] = (
    ("rt-equivalent / kelly", "rt-equivalent", "kelly", {"duration": 1.0, **_RT1}),
    ("rt-equivalent / slotine_li", "rt-equivalent", "slotine_li", {"duration": 1.0, **_RT1}),
    ("rt-equivalent + Kalman / kelly", "rt-equivalent", "kelly",
     {"observer": "kalman", "kalman.gain": "dare", "encoder.counts": 2000, "input_delay": 1,
      "duration": 1.0, **_RT1}),
)
#: the batch size and thread counts measured (``None``: the ``MjData`` loop of before)
BATCH_SIZE, BATCH_THREADS = 32, (None, 1, 2)


def _floor_of(cfg: RunSpec, controller: str, calls: int, episode: Episode) -> Any:
    """The floor of a recorded episode, as a callable that runs it once."""
    return Floor(cfg, controller, episode, calls).run


def _batched(repeat: int) -> dict[str, float]:
    """A study's cost per episode at 1 ms when its episodes are stepped together
    (:mod:`bench.sim.batch`), against the single-episode floor: the ``MjData`` loop and
    MuJoCo's thread pool on 1 and 2 threads (:mod:`bench.sim.pooled`). Returns the ratio
    of each case at B = :data:`BATCH_SIZE` on the default threads, by label."""
    from bench.experiments.episode import episode_setup
    from bench.sim.batch_perf import format_row, measure_batch
    from bench.sim.pooled import THREADS

    print(f"\nBatched 1-s episodes at 1 ms (a Monte Carlo task steps B episodes together), "
          f"per episode (loop: one mj_step per episode; nT: mujoco.batch on n threads, "
          f"default {THREADS}); target ratio <= {BATCHED_TARGET:g}:")
    out = {}
    for label, sc, c, ov in BATCH_CASES:
        cfg = get_scenario(sc).effective(ov, c)
        calls = round(_count_pin_calls(cfg, c))
        r = measure_batch(partial(episode_setup, cfg, c), partial(_floor_of, cfg, c, calls),
                          sizes=(BATCH_SIZE,), repeat=max(3, repeat), threads=BATCH_THREADS)
        print("  " + format_row(label, r))
        out[label] = r["threads_ratio"][BATCH_SIZE, THREADS]
    return out


def _throughput() -> Any:
    """A Monte Carlo study's throughput on 1 and 2 workers (processes, threads), and
    ``dask-local``'s overhead against ``processes``, cold and warm, measured side by side
    (:mod:`bench.mc.throughput`)."""
    import os

    from bench.mc.throughput import OVERHEAD_TARGET, OVERRIDES, measure_throughput

    load0 = os.getloadavg()
    r = measure_throughput()
    load1 = os.getloadavg()
    print(f"\nMonte Carlo throughput ({r.runs} runs of rt-motor, kelly + slotine_li, "
          f"{OVERRIDES['duration']:g}-s episodes at {1e3 * OVERRIDES['control_period']:g} ms; "
          f"load average {load0[0]:.1f} -> {load1[0]:.1f}):")
    for label, rate in r.rate.items():
        print(f"  {label:20s} {rate:7.1f} episodes/s   ({r.wall_s[label]:6.1f} s)")
    print(f"  2 vs 1 worker: threads {r.speedup_threads:.2f}, processes {r.speedup:.2f}  "
          f"(target >= {SPEEDUP_2:g})")
    print(f"  dask-local vs processes: cold {r.dask_overhead_pct:+.1f} %, warm "
          f"{r.dask_warm_overhead_pct:+.1f} %  (target <= {OVERHEAD_TARGET:g} % at "
          f"{DASK_RUNS} runs; a cold cluster that only starts, imports and closes: "
          f"{r.dask_fixed_s:.1f} s)")
    return r


#: the study sizes of the scaling line, and its episodes (rt-motor / kelly, 0.25 s at 1 ms,
#: θ̂(0) drawn per episode as a study draws it), stepped in batches of :data:`BATCH_SIZE`
SCALING_N = (64, 256, 1024)
SCALING_CASE = ("rt-motor", "kelly", {"duration": 0.25, **_RT1})


def measure_scaling(ns: tuple[int, ...] = SCALING_N, repeat: int = 2,
                    case: tuple[str, str, dict[str, Any]] = SCALING_CASE) -> dict[int, float]:
    """Cost per episode [s] of ``n`` episodes for each ``n`` of ``ns``: setups built and run
    in batches of :data:`BATCH_SIZE` (:func:`~bench.sim.batch.simulate_many`), the sizes
    interleaved, best of ``repeat`` rounds. Linear cost is a constant cost per episode."""
    from bench.experiments.episode import episode_setup
    from bench.sim.batch import simulate_many

    if repeat < 1:
        raise OutOfRangeError("repeat", repeat, ">= 1")
    if not ns or any(n < 1 for n in ns):
        raise OutOfRangeError("ns", list(ns), "study sizes >= 1")
    sc, c, ov = case
    fractions = np.linspace(0.5, 1.0, max(ns))
    cfgs = [get_scenario(sc).effective({**ov, "theta0_fraction": float(f)}, c)
            for f in fractions]
    simulate_many([episode_setup(cfg, c) for cfg in cfgs[:BATCH_SIZE]])  # warm-up
    best = {n: np.inf for n in ns}
    for _ in range(repeat):
        for n in ns:
            t0 = time.perf_counter()
            for i in range(0, n, BATCH_SIZE):
                simulate_many([episode_setup(cfg, c) for cfg in cfgs[i:min(i + BATCH_SIZE, n)]])
            best[n] = min(best[n], (time.perf_counter() - t0) / n)
    return best


def _scaling() -> dict[int, float]:
    sc, c, ov = SCALING_CASE
    per = measure_scaling()
    n0 = min(per)
    print(f"\nScaling ({sc} / {c}, {ov['duration']:g}-s episodes at 1 ms, batches of "
          f"{BATCH_SIZE}), cost per episode; target within {LINEAR_PCT:g} % of N = {n0}'s:")
    for n, t in per.items():
        dev = 100.0 * (t / per[n0] - 1.0)
        print(f"  N = {n:5d}: {1e3 * t:6.2f} ms per episode, {1.0 / t:6.1f} episodes/s, "
              f"{dev:+5.1f} %  {'met' if dev <= LINEAR_PCT else 'missed'}")
    return per


def _num(x: float | None, fmt: str) -> str:
    return "not run" if x is None else fmt.format(x)


def _verdict(met: bool | None) -> str:
    return "not measured here" if met is None else ("met" if met else "missed")


def print_targets(single: dict[tuple[str, str, int], float], batched: dict[str, float], mc: Any,
                  scale: dict[int, float]) -> list[tuple[str, str, str, str]]:
    """Print (and return) the performance table: each measure, its value in this run, its
    target and met / missed. ``single``: harness / floor by (scenario, controller, control
    period [ms]); ``make bench`` and ``make test`` are timed by those targets themselves, not
    here."""
    def ratios(*keys: tuple[str, str, int]) -> tuple[str, float]:
        v = [single[k] for k in keys]
        return "; ".join(f"{x:.2f}" for x in v), max(v)

    r8, m8 = ratios(("rt-equivalent", "kelly", 8), ("puma-nominal-8ms", "kelly", 8))
    r1, m1 = ratios(("rt-equivalent", "kelly", 1), ("puma-nominal", "kelly", 1))
    kb = ("rt-equivalent / kelly", "rt-equivalent + Kalman / kelly")
    rb = "; ".join(f"{batched[k]:.2f}" for k in kb)
    n0 = min(scale)
    dev = max(100.0 * (t / scale[n0] - 1.0) for t in scale.values())
    dask_at = f" at {mc.runs} runs" + ("" if mc.runs >= DASK_RUNS else
                                       f" (target's size {DASK_RUNS}: not run here)")
    rows = [
        ("8 ms harness / floor (RT, Kelly; PUMA)", r8, f"<= {TARGET_8MS:g}",
         _verdict(m8 <= TARGET_8MS)),
        ("1 ms single episode / floor (RT; PUMA)", r1, f"<= {TARGET_1MS:g}",
         _verdict(m1 <= TARGET_1MS)),
        (f"batched 1 ms, B = {BATCH_SIZE} (ideal; Kalman)", rb, f"<= {BATCHED_TARGET:g}",
         _verdict(max(batched[k] for k in kb) <= BATCHED_TARGET)),
        ("Monte Carlo, 2 threads vs 1 (one process)", _num(mc.speedup_threads, "{:.2f}"),
         f">= {SPEEDUP_2:g}", _verdict(None if mc.speedup_threads is None
                                       else mc.speedup_threads >= SPEEDUP_2)),
        ("Monte Carlo, 2 processes vs 1", f"{mc.speedup:.2f}", f">= {SPEEDUP_2:g}",
         _verdict(mc.speedup >= SPEEDUP_2)),
        ("dask-local vs processes, cold cluster",
         _num(mc.dask_overhead_pct, "{:+.1f} %") + dask_at,
         f"<= {DASK_PCT:g} % at {DASK_RUNS}", _verdict(
             None if mc.dask_overhead_pct is None or mc.runs < DASK_RUNS
             else mc.dask_overhead_pct <= DASK_PCT)),
        ("dask-local vs processes, warm cluster",
         _num(mc.dask_warm_overhead_pct, "{:+.1f} %") + dask_at,
         f"<= {DASK_PCT:g} % at {DASK_RUNS}", _verdict(
             None if mc.dask_warm_overhead_pct is None or mc.runs < DASK_RUNS
             else mc.dask_warm_overhead_pct <= DASK_PCT)),
        (f"scaling N = {', '.join(map(str, scale))} (cost per episode vs N = {n0})",
         f"{dev:+.1f} %", f"<= {LINEAR_PCT:g} %", _verdict(dev <= LINEAR_PCT)),
        ("make bench, cold results folder", "run make bench (it times itself)",
         "<= 2 min 30 s", _verdict(None)),
        ("make test", "run make test", "<= 3 min; a quick subset <= 60 s", _verdict(None)),
    ]
    w = max(len(r[0]) for r in rows)
    v = max(len(r[1]) for r in rows)
    print(f"\n{'measure':{w}s}  {'this run':{v}s}  {'target':32s}  verdict")
    for m, val, tgt, ver in rows:
        print(f"{m:{w}s}  {val:{v}s}  {tgt:32s}  {ver}")
    return rows
