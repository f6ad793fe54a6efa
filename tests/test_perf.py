"""``make perf``'s floor is the same work as the harness's episode (no timing here).

The floor must replay the same physics (the recorded inputs, open loop, integrate the recorded
trajectory bit for bit) and make the same number of Pinocchio regressor calls per step.
"""

from __future__ import annotations

import pytest

from bench.experiments.episode import run_episode
from bench.experiments.scenarios import get_scenario
from bench.perf import Floor, _count_pin_calls


@pytest.mark.parametrize(("scenario", "controller"), [("rt-equivalent", "kelly"),
                                                      ("rt-motor", "slotine_li")])
def test_floor_replays_the_episode_and_its_pinocchio_calls(scenario, controller):
    cfg = get_scenario(scenario).effective({"control_period": 0.008, "duration": 0.5}, controller)
    assert _count_pin_calls(cfg, controller) == 2.0  # the two-call polarised regressor
    ep = run_episode(cfg, controller)
    assert ep.diverged is None
    floor = Floor(cfg, controller, ep, 2)
    assert floor.replays_episode()
    floor.run()  # the timed loop starts from the episode's initial state every time
    assert floor.replays_episode()
    assert len(floor.u) == len(ep.t) == round(0.5 / 0.008)  # one input per control step


def test_floor_replay_check_can_fail():
    """Inputs 1 % off after the first step do not reproduce the recorded trajectory."""
    cfg = get_scenario("rt-equivalent").effective({"control_period": 0.008, "duration": 0.5},
                                                  "kelly")
    ep = run_episode(cfg, "kelly")
    floor = Floor(cfg, "kelly", ep, 2)
    floor.u = floor.u[:1] + [u * 1.01 for u in floor.u[1:]]
    assert not floor.replays_episode()


def test_scaling_measures_a_cost_per_episode_at_each_size():
    """The scaling line runs (its numbers are ``make perf``'s business, not a test's)."""
    from bench.perf import measure_scaling

    per = measure_scaling((2, 3), repeat=1, case=("rt-motor", "kelly", {"duration": 0.02}))
    assert set(per) == {2, 3} and all(0 < t < 10 for t in per.values())


def test_the_table_says_met_missed_or_not_measured(capsys):
    """Each row's verdict follows its target; dask-local's is given only at the target's size,
    make bench's and make test's are not measured by make perf."""
    from bench.mc.throughput import Throughput
    from bench.perf import print_targets

    # the RT robot at 8 ms and at 1 ms are rows of their own (one scenario, two periods)
    single = {("rt-equivalent", "kelly", 8): 1.2, ("puma-nominal-8ms", "kelly", 8): 1.31,
              ("rt-equivalent", "kelly", 1): 2.45, ("puma-nominal", "kelly", 1): 2.4}
    batched = {"rt-equivalent / kelly": 1.25, "rt-equivalent + Kalman / kelly": 1.29}
    wall = {"processes ×1": 10.0, "processes ×2": 5.0, "dask-local ×2": 5.25}
    small = Throughput(runs=640, jobs=2, wall_s=wall)
    rows = print_targets(single, batched, small, {64: 1.0, 256: 1.05, 1024: 1.11})
    verdicts = [r[3] for r in rows]
    assert verdicts[:3] == ["missed", "met", "met"]  # 1.31 > 1.3: the PUMA misses
    assert verdicts[3] == "not measured here"  # no threads run
    assert verdicts[4] == "met"  # processes 2.0 >= 1.9
    assert verdicts[5:7] == ["not measured here"] * 2  # 640 runs, not 2560; no warm run
    assert verdicts[7] == "missed"  # +11 % > 10 %
    assert verdicts[8:] == ["not measured here"] * 2
    big = Throughput(runs=2560, jobs=2, wall_s={**wall, "threads ×1": 10.0, "threads ×2": 5.5,
                                                 "dask-local ×2 warm": 5.6})
    rows = print_targets(single, batched, big, {64: 1.0, 1024: 1.1})
    assert [r[3] for r in rows[3:7]] == ["missed", "met", "met", "missed"]  # 1.82; +5 %; +12 %
    out = capsys.readouterr().out
    assert "<= 1.3" in out and "+5.0 %" in out and "1.20; 1.31" in out and "2.45; 2.40" in out
