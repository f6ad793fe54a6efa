"""The §5.3 design (bench/experiments/design.py): the gains from ω0 and β, applied to a law's
values in one step of the resolution."""

from __future__ import annotations

import numpy as np
import pytest

from bench.errors import ConfigError
from bench.experiments.design import apply, designed_gains
from bench.experiments.scenarios import get_scenario


def test_the_design_is_one_step() -> None:
    design = designed_gains([2.0, 3.0], 0.5, np.diag([4.0, 5.0]), 2)
    values, names = apply("kelly", ("kv", "kp", "lambda"), {"kv": 1.0, "lambda": 7.0}, design,
                          explicit=())
    assert values == {"kv": [2.0, 3.0], "kp": [4.0, 9.0], "lambda": 7.0}
    assert names["kp"] == "kelly.kp (designed from omega0, beta)" and "Lambda" not in names
    with pytest.raises(ConfigError, match=r"kelly\.kv and omega0 are both set"):
        apply("kelly", ("kv",), {"kv": 1.0}, design, explicit=("kelly.kv",))
    spec = get_scenario("xy-exp-rigid-diagonal").effective({}, "slotine_li")
    w0, b = np.asarray(spec["omega0"]), spec["beta"]
    np.testing.assert_array_equal(spec.law().params.Lambda, w0 / (2.0 * b))


def test_every_built_in_law_declares_a_designed_gain() -> None:
    """So ``omega0`` acts on every built-in law (``apply`` skips a gain a law lacks)."""
    import controllers
    from bench.experiments.design import DESIGNED

    for name, cls in controllers.CONTROLLERS.items():
        assert DESIGNED & set(cls.Params.specs()), name


def _gains(spec, c: str) -> dict:
    from bench.experiments.design import DESIGNED

    rec = spec.record()
    return {k: rec[k] for k in (f"{c}.{g}" for g in DESIGNED) if k in rec}


@pytest.mark.parametrize("c", ["kelly", "slotine_li"])
def test_omega0_changes_the_gains_in_every_scenario(c: str) -> None:
    """No scenario takes its gains in a way the design cannot replace: in each one (those
    whose gains the sources print included, rt-*, xy-*), two values of omega0 give two sets
    of gains of a law of each design family (kv, kp; kd, Lambda), or omega0 is refused."""
    from bench.experiments.scenarios import SCENARIOS

    for name, sc in SCENARIOS.items():
        try:
            a, b = (sc.effective({"omega0": w}, c) for w in (3.0, 5.0))
        except ConfigError:
            continue
        ga, gb = _gains(a, c), _gains(b, c)
        assert ga and ga != gb, (name, c)


OWN_GAINS = '''
import numpy as np
from controllers import Controller


class OwnGains(Controller):
    """A PD law whose gains have names of its own (none the design sets)."""
    adaptive = False

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        return 50.0 * (ref_q - q) + 10.0 * (ref_qd - qd), np.zeros_like(x)
'''


def test_omega0_on_a_law_without_designed_gains_is_refused(isolated_controllers, tmp_path,
                                                           capsys) -> None:
    """An outside law without kv, kp, kd or Lambda: omega0 would change nothing (it ran
    with the same result for every omega0); now one line naming the law and the gains."""
    from bench.cli.main import main

    p = tmp_path / "own.py"
    p.write_text(OWN_GAINS)
    rc = main(["run", "rt-equivalent", "--controller", f"{p}:OwnGains", "--set", "omega0=3",
               "--set", "duration=0.05"])
    out, err = capsys.readouterr()
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1, err
    assert "omega0 does nothing for own_gains" in err and "Lambda, kd, kp, kv" in err, err
    assert main(["run", "rt-equivalent", "--controller", f"{p}:OwnGains",
                 "--set", "duration=0.05"]) == 0
