"""The referee between the harness and every law (bench/sim/law.py, controllers/guard.py).

A law cannot change the record: its inputs are read-only (a write raises, one line naming the
law, the sample and the input), so ``q[...] = ref_q`` cannot score 0 and the numpy idiom
``e = ref_q; e -= q`` is refused instead of corrupting the recorded reference. Every output
of every sample is checked: real numbers, ``tau`` of shape ``(n,)`` exactly (no broadcast of
``n - 1``), ``xdot`` of the state's shape; a violation late in the run is one line with the
law, the sample and its time (exit 2). What the user's code prints goes to the run's record,
never to ``--json`` stdout; its ``sys.exit`` is the law's failure. A built-in law's records
are unchanged by the referee (its outputs take the fast path).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

LAWS = '''
import sys
from dataclasses import dataclass

import numpy as np
from controllers import Controller
from benchcore.params import Params


class _Base(Controller):
    adaptive = False

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        return 50.0 * (ref_q - q) + 10.0 * (ref_qd - qd), np.zeros_like(x)


class Clean(_Base):
    name = "clean_pd"


class CheatQ(_Base):
    name = "cheat_q"

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        q[...] = ref_q
        return super().law(t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x)


class CheatRef(_Base):
    name = "cheat_ref"

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        ref_q[...] = q
        return super().law(t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x)


class Idiom(_Base):
    name = "idiom"

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        e = ref_q
        e -= q
        return 50.0 * e + 10.0 * (ref_qd - qd), np.zeros_like(x)


class WritesX(_Base):
    name = "writes_x"

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        x[:] = 0.0
        return super().law(t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x)


class Late(_Base):
    """From t = 0.1 s on, the output named by ``KIND``."""

    KIND = ""

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        tau, xdot = super().law(t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x)
        if t < 0.1:
            return tau, xdot
        k = self.KIND
        if k == "short":
            return tau[:-1], xdot
        if k == "long":
            return np.zeros(self.n + 1), xdot
        if k == "complex":
            return tau + 0j, xdot
        if k == "str":
            return np.array(["a"] * self.n), xdot
        if k == "object":
            return np.array([object()] * self.n, dtype=object), xdot
        if k == "xdot":
            return tau, np.zeros(x.size + 1)
        if k == "column":
            return tau[:, None], xdot
        if k == "scalar":
            return 1.0, xdot
        if k == "triple":
            return tau, xdot, None
        return tau, xdot


class Short(Late):
    name = "late_short"
    KIND = "short"


class Long(Late):
    name = "late_long"
    KIND = "long"


class Complex(Late):
    name = "late_complex"
    KIND = "complex"


class Str(Late):
    name = "late_str"
    KIND = "str"


class Obj(Late):
    name = "late_object"
    KIND = "object"


class Xdot(Late):
    name = "late_xdot"
    KIND = "xdot"


class Column(Late):
    name = "late_column"
    KIND = "column"


class Scalar(Late):
    name = "late_scalar"
    KIND = "scalar"


class Triple(Late):
    name = "late_triple"
    KIND = "triple"


class Lists(_Base):
    """Plain lists of numbers are real numbers of the right shape: accepted."""

    name = "lists"

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        tau, xdot = super().law(t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x)
        return [float(v) for v in tau], list(xdot)


class Prints(_Base):
    name = "prints"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        print("hello from the constructor")

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        if t == 0.0:
            print("hello from the law")
            print("and to stderr", file=sys.stderr)
        return super().law(t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x)


class Exit0(_Base):
    name = "exits_0"

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        if t >= 0.1:
            sys.exit(0)
        return super().law(t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x)


class Exit3(_Base):
    name = "exits_3"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        sys.exit(3)


@dataclass(frozen=True)
class PlainParams(Params):
    gain: float = 1.0


class NoSpec(_Base):
    name = "no_spec"
    Params = PlainParams


class NegativeExtra(_Base):
    name = "negative_extra"

    def n_extra(self):
        return -1


class ShortState(_Base):
    """A state shorter than its estimates (the record reads θ̂ from its first p entries)."""
    name = "short_state"

    def initial_state(self, q, qd, ref_q, ref_qd):
        return np.zeros(self.p - 1)


class NoState(ShortState):
    name = "no_state"
    adaptive = False

    def initial_state(self, q, qd, ref_q, ref_qd):
        return np.zeros(0)
'''


@pytest.fixture
def laws(tmp_path: Path) -> Path:
    p = tmp_path / "referee_laws.py"
    p.write_text(LAWS)
    return p


def _run(capsys: pytest.CaptureFixture[str], ref: str) -> tuple[int, str, str]:
    from bench.cli.main import main

    rc = main(["run", "rt-motor", "--controller", ref, "--set", "duration=0.5", "--json"])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def _one_line(err: str) -> str:
    assert err.count("\n") == 1, err
    return err


def test_the_clean_law_runs(isolated_controllers: Any, laws: Path,
                            capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = _run(capsys, f"{laws}:Clean")
    assert (rc, err) == (0, ""), err
    met = json.loads(out)
    assert met["complete"] is True and min(met["rms_error"]) > 1e-4  # a PD law lags


@pytest.mark.parametrize(("cls", "which"), [("CheatQ", "q"), ("CheatRef", "ref_q"),
                                            ("Idiom", "ref_q"), ("WritesX", "x")])
def test_a_law_cannot_write_into_the_record(isolated_controllers: Any, laws: Path,
                                            capsys: pytest.CaptureFixture[str], cls: str,
                                            which: str) -> None:
    """No score of 0: the write is refused at sample 0, one line naming the law."""
    rc, out, err = _run(capsys, f"{laws}:{cls}")
    assert (rc, out) == (2, "")
    err = _one_line(err)
    assert str(laws) in err and "sample 0 (t = 0 s)" in err
    assert "read-only" in err and "copy" in err


@pytest.mark.parametrize(("cls", "says"), [
    # rt-motor samples at 0.25 ms: t = 0.1 s is sample 400
    ("Short", "tau of shape (1,) at sample 400 (t = 0.1 s); expected (2,)"),
    ("Long", "tau of shape (3,) at sample 400 (t = 0.1 s); expected (2,)"),
    ("Complex", "tau of type complex128 at sample 400 (t = 0.1 s); expected real numbers"),
    ("Str", "tau of type <U1 at sample 400 (t = 0.1 s); expected real numbers"),
    ("Obj", "tau of type object at sample 400 (t = 0.1 s); expected real numbers"),
    ("Xdot", "xdot of shape (4,) at sample 400 (t = 0.1 s); expected (3,)"),
    ("Column", "tau of shape (2, 1) at sample 400 (t = 0.1 s); expected (2,)"),
    ("Scalar", "tau of shape () at sample 400 (t = 0.1 s); expected (2,)"),
    ("Triple", "must return (tau, xdot), got tuple of 3 at sample 400 (t = 0.1 s)"),
])
def test_every_output_is_checked(isolated_controllers: Any, laws: Path,
                                 capsys: pytest.CaptureFixture[str], cls: str,
                                 says: str) -> None:
    """A bad output after the first sample (1 ms) is one line, never broadcast or cast."""
    rc, out, err = _run(capsys, f"{laws}:{cls}")
    assert (rc, out) == (2, "")
    err = _one_line(err)
    assert str(laws) in err and says in err, err
    assert "internal error" not in err


def test_lists_of_numbers_are_accepted_as_arrays(isolated_controllers: Any, laws: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = _run(capsys, f"{laws}:Lists")
    rc2, out2, _ = _run(capsys, f"{laws}:Clean")
    assert (rc, err, rc2) == (0, "", 0)
    a, b = json.loads(out), json.loads(out2)
    assert a["rms_error"] == b["rms_error"]  # the same numbers, bit for bit


def test_prints_go_to_the_record_not_to_stdout(isolated_controllers: Any, laws: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    """``--json`` stays JSON; the text is in the record (``Episode.law_output``)."""
    rc, out, err = _run(capsys, f"{laws}:Prints")
    assert (rc, err) == (0, ""), err
    met = json.loads(out)  # strict JSON: nothing else on stdout
    assert met["complete"] is True
    import controllers
    from bench.experiments.episode import run_episode
    from bench.experiments.scenarios import get_scenario

    name = controllers.get(f"{laws}:Prints").name
    ep = run_episode(get_scenario("rt-motor").effective({"duration": 0.01}, name), name)
    cap = capsys.readouterr()
    assert (cap.out, cap.err) == ("", "")
    assert "hello from the constructor" in ep.law_output
    assert "hello from the law" in ep.law_output and "and to stderr" in ep.law_output


@pytest.mark.parametrize(("cls", "says"), [
    ("Exit0", "law called sys.exit(0) at sample 400 (t = 0.1 s)"),
    ("Exit3", "the constructor called sys.exit(3)"),
])
def test_sys_exit_is_the_laws_failure(isolated_controllers: Any, laws: Path,
                                      capsys: pytest.CaptureFixture[str], cls: str,
                                      says: str) -> None:
    rc, out, err = _run(capsys, f"{laws}:{cls}")
    assert (rc, out) == (2, "")
    err = _one_line(err)
    assert str(laws) in err and says in err, err


@pytest.mark.parametrize(("cls", "says"), [
    ("NoSpec", "PlainParams.gain has no spec: declare it with controllers.param(...)"),
    ("NegativeExtra", "n_extra() must be an integer >= 0 (got -1)"),
    # the fuzzer's finds: a state without the estimates ended in an internal error
    ("ShortState", "initial_state returned shape (2,); expected (3,) real numbers"),
    ("NoState", "initial_state returned shape (0,); expected (3,) real numbers"),
])
def test_bad_declarations_are_one_line(isolated_controllers: Any, laws: Path,
                                       capsys: pytest.CaptureFixture[str], cls: str,
                                       says: str) -> None:
    rc, out, err = _run(capsys, f"{laws}:{cls}")
    assert (rc, out) == (2, "")
    err = _one_line(err)
    assert says in err and "internal error" not in err, err


def test_builtin_laws_get_read_only_inputs(run_scenario: Any) -> None:
    """A built-in law runs on the same read-only inputs and its record is the truth: the
    recorded reference is the trajectory's, and the record's arrays stay writeable copies."""
    ep = run_scenario("rt-motor", "slotine_li", duration=0.2)
    assert ep.complete if hasattr(ep, "complete") else ep.diverged is None
    from bench.experiments.scenarios import get_scenario

    spec = get_scenario("rt-motor").effective({"duration": 0.2}, "slotine_li")
    ref = spec.robot.built.reference(ep.t)[0]
    assert np.array_equal(ep.ref_q, ref)


def test_read_only_views_cost_nothing_and_refuse_writes() -> None:
    """The law sees views of the records that refuse writes; the harness still writes."""
    from bench.sim.law import read_only

    rec = np.zeros((3, 2))
    view = read_only(rec)
    with pytest.raises(ValueError, match="read-only"):
        view[0, 0] = 1.0
    rec[1] = 5.0
    assert view[1].tolist() == [5.0, 5.0] and np.shares_memory(view, rec)


def _outputs() -> Any:
    """Hypothesis: what a law might return (arrays of every kind and shape, lists, scalars,
    tuples of the wrong length, None, text)."""
    from hypothesis import strategies as st
    from hypothesis.extra import numpy as hnp

    dtypes = st.sampled_from(["f8", "f4", "i8", "u1", "?", "c16", "U2", "O"])
    arrays = st.builds(lambda d, s: np.zeros(s, dtype=d), dtypes,
                       hnp.array_shapes(min_dims=0, max_dims=2, max_side=4))
    leaf = st.one_of(arrays, st.floats(), st.integers(-5, 5), st.text(max_size=2), st.none(),
                     st.lists(st.floats(allow_nan=False), max_size=4),
                     st.lists(st.one_of(st.floats(), st.lists(st.floats(), max_size=2)),
                              max_size=3))
    return st.one_of(st.tuples(leaf, leaf), st.lists(leaf, max_size=3), leaf)


def test_the_referee_accepts_exactly_the_rules_and_says_so_in_one_line() -> None:
    """Any output: float64 arrays of the exact shapes, equal numbers, or a LawOutputError of
    one line naming what was wrong; never another exception."""
    from hypothesis import given, settings

    from controllers.guard import AT, LawOutputError, check_output

    @settings(max_examples=400, deadline=None, derandomize=True)
    @given(out=_outputs())
    def prop(out: Any) -> None:
        try:
            tau, xdot = check_output(out, 2, (3,), "law")
        except LawOutputError as exc:
            msg = str(exc.at(7, 0.5))
            assert AT not in msg and "at sample 7 (t = 0.5 s)" in msg and "\n" not in msg
            assert any(w in msg for w in ("tau", "xdot", "(tau, xdot)"))
            return
        assert tau.dtype == np.float64 and tau.shape == (2,)
        assert xdot.dtype == np.float64 and xdot.shape == (3,)
        assert np.array_equal(tau, np.asarray(out[0], dtype=float), equal_nan=True)
        assert np.asarray(out[0]).dtype.kind in "fiu" and np.asarray(out[1]).dtype.kind in "fiu"

    prop()
