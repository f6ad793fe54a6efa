"""Every registered scenario and sweep resolves (registration does not validate)."""

from __future__ import annotations

import pytest

from bench.experiments.scenarios import SCENARIOS, SWEEPS


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_scenario_resolves(name):
    sc = SCENARIOS[name]
    cfg = sc.effective()
    assert cfg["duration"] > 0 and cfg["robot"]
    for c in sc.by_controller:
        assert sc.effective(controller=c).controller == c


@pytest.mark.parametrize("name", sorted(SWEEPS))
def test_every_sweep_point_resolves(name):
    sw = SWEEPS[name]
    for v in sw.values:
        for c in sw.controllers:
            cfg = SCENARIOS[sw.scenario].effective({**sw.extra, sw.key: v}, c)
            assert cfg.controller == c


def test_trajectory_acts_in_every_scenario():
    """Each other trajectory of a scenario's robot gives another reference (or is refused):
    ``trajectory=`` never picks a reference the run then ignores. A model-file arm declares
    one trajectory (``excitation``): another name is refused as unknown."""
    import numpy as np

    from bench.errors import ConfigError

    t = np.linspace(0.0, 2.0, 101)
    pairs = 0
    for name, sc in sorted(SCENARIOS.items()):
        base = sc.effective(controller="kelly").robot.built
        ref = base.reference(t)
        for tr in base.trajectories:
            if tr == base.trajectory:
                continue
            try:
                other = sc.effective({"trajectory": tr}, "kelly").robot.built
            except ConfigError:
                continue
            got = other.reference(t)
            assert other.trajectory == tr
            assert not all(np.array_equal(a, b) for a, b in zip(ref, got, strict=True)), \
                (name, tr)
            pairs += 1
    assert pairs >= 30  # the catalogue's robots with several trajectories (rt, xy, panda-real)
