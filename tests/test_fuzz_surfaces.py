"""Property-based fuzz tests of the surfaces a hostile user controls besides the
configuration (tests/test_fuzz.py fuzzes that, the Monte Carlo store and URDF limits): an
**outside law** (a controller file whose outputs and side effects are random), a **scheduler
address**, an **MJCF model file** with random numbers, and a **tuning database** with random
bytes.

The property is the CLI's: no uncaught exception, exit 0 with one strict JSON object on
stdout (``run --json``), or exit 2 with one line on stderr; for a tuning database, Optuna is
given it or one :class:`~bench.errors.ResultsError` line is raised. Each strategy is small
(tens of examples, ``FUZZ_EXAMPLES`` caps them as in tests/test_fuzz.py) so CI runs them.
"""

from __future__ import annotations

import hashlib
import json
import socket
import sqlite3
import time
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from tests.test_fuzz import CI, EXAMPLES, Result, call

pytestmark = pytest.mark.fuzz

SETTINGS = dict(deadline=None, derandomize=CI, database=None,
                suppress_health_check=[HealthCheck.too_slow,
                                       HealthCheck.function_scoped_fixture])


def _strict_json(text: str) -> dict[str, Any]:
    def reject(name: str) -> Any:
        raise ValueError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=reject)


def _cli_property(argv: list[str], res: Result) -> None:
    """Exit 0 with one strict JSON object, or exit 2 with one line; nothing escapes."""
    assert res.exc is None, (argv, res.exc)
    assert "Traceback" not in res.err and "internal error" not in res.err, (argv, res.err)
    if res.rc == 0:
        assert isinstance(_strict_json(res.out), dict), (argv, res.out)
    else:
        assert res.rc == 2, (argv, res.rc, res.err)
        assert res.out == "" and len(res.err.strip().splitlines()) == 1, (argv, res.err)


# --- outside laws -------------------------------------------------------------------------------
#: what the law returns as tau (n = 2 on rt-equivalent): right and wrong shapes, kinds, values
TAU = {"right": "np.zeros(self.n)", "short": "np.zeros(self.n - 1)",
       "long": "np.zeros(self.n + 1)", "column": "np.zeros((self.n, 1))", "scalar": "0.0",
       "list": "[0.0] * self.n", "ints": "np.zeros(self.n, dtype=int)",
       "complex": "np.zeros(self.n) + 1j", "string": "np.array(['a'] * self.n)",
       "bool": "np.zeros(self.n, dtype=bool)", "object": "np.array([None] * self.n)",
       "nan": "np.full(self.n, np.nan)", "inf": "np.full(self.n, np.inf)",
       "huge": "np.full(self.n, 1e300)", "none": "None"}
XDOT = {"right": "np.zeros_like(x)", "short": "np.zeros(x.size + 1)", "none": "None",
        "nan": "np.full_like(x, np.nan)"}
#: what else the law does at the chosen sample
ACTS = {"nothing": "pass", "print": "print('hello', flush=True)",
        "write_q": "q[...] = ref_q", "write_ref": "ref_q[...] = q",
        "exit0": "sys.exit(0)", "exit3": "sys.exit(3)", "raise": "raise ValueError('no')",
        "stderr": "sys.stderr.write('warn\\n')"}
LAW = '''
import sys
import numpy as np
from controllers import Controller


class {name}(Controller):
    """A fuzzed outside law."""
    adaptive = False

    def initial_state(self, q, qd, ref_q, ref_qd):
        return np.zeros({nx})

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        self.k = getattr(self, "k", -1) + 1
        if self.k == {at}:
            {act}
            return {tau}, {xdot}
        return 10.0 * (ref_q - q), np.zeros_like(x)
'''


@st.composite
def outside_laws(draw: Any) -> str:
    """The text of a law file: at sample 0, 3 or 30 it acts and returns random outputs."""
    fields = {"at": draw(st.sampled_from([0, 3, 30])), "nx": draw(st.sampled_from([0, 1, 2])),
              "tau": TAU[draw(st.sampled_from(sorted(TAU)))],
              "xdot": XDOT[draw(st.sampled_from(sorted(XDOT)))],
              "act": ACTS[draw(st.sampled_from(sorted(ACTS)))]}
    digest = hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()[:10]
    return LAW.format(name=f"Fuzz{digest}", **fields)


@settings(max_examples=min(EXAMPLES, 30), **SETTINGS)
@given(text=outside_laws())
def test_fuzz_outside_laws_are_scored_or_one_line(text: str, tmp_path_factory: Any,
                                                  isolated_controllers: Any) -> None:
    """Any output at any sample, prints, writes into the inputs, ``sys.exit``: a run, or
    one line naming what the law did (tests/test_referee.py has each case by hand)."""
    folder = tmp_path_factory.mktemp("law")
    path = folder / "fuzz_law.py"
    path.write_text(text)
    cls = text.split("class ", 1)[1].split("(", 1)[0]
    argv = ["run", "rt-equivalent", "--controller", f"{path}:{cls}", "--set", "duration=0.05",
            "--json"]
    try:
        _cli_property(argv, call(argv))
    finally:
        isolated_controllers()


# --- scheduler addresses --------------------------------------------------------------------------
def _closed_port() -> int:
    """A local port where nothing listens (bound for a moment, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@st.composite
def scheduler_specs(draw: Any) -> str:
    """A ``--scheduler`` that cannot work: unknown names, malformed ``tcp://`` addresses, a
    closed local port (IP literals only: no name lookup in CI)."""
    kind = draw(st.sampled_from(["word", "tcp-text", "tcp-port", "tcp-closed"]))
    if kind == "word":
        return draw(st.text(st.characters(codec="ascii", exclude_characters="\x00"),
                            min_size=0, max_size=12).filter(
            lambda s: s not in ("processes", "threads", "serial", "dask-local")))
    if kind == "tcp-text":
        return "tcp://" + draw(st.sampled_from(["", ":", "[::1", "127.0.0.1:", ":8786",
                                                "127.0.0.1:port", "1.2.3:4:5", "%%:1"]))
    if kind == "tcp-port":
        return f"tcp://127.0.0.1:{draw(st.sampled_from([-1, 0, 65536, 10**6]))}"
    return f"tcp://127.0.0.1:{_closed_port()}"


@settings(max_examples=min(EXAMPLES, 25), **SETTINGS)
@given(spec=scheduler_specs())
def test_fuzz_scheduler_addresses_fail_in_one_line(spec: str, tmp_path_factory: Any) -> None:
    """``mc --scheduler SPEC``: one line, exit 2, within the connect timeout (no hang)."""
    from bench.mc.schedulers import CONNECT_TIMEOUT

    out = tmp_path_factory.mktemp("sched")
    argv = ["mc", "rt-equivalent-8ms", "--controller", "kelly", "--episodes", "1",
            "--scheduler", spec, "--out", str(out), "--set", "duration=0.05"]
    t0 = time.monotonic()
    res = call(argv)
    assert time.monotonic() - t0 < CONNECT_TIMEOUT + 5, argv
    _cli_property(argv, res)
    assert res.rc == 2, (argv, res.out)


# --- MJCF model files ------------------------------------------------------------------------------
ARM = """<mujoco model="fuzz">{size}
  <worldbody>
    <body name="link1" pos="{pos1}">
      <joint name="j1" type="hinge" axis="{axis}" {range} damping="{damping}"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="{radius}" mass="{mass1}"/>
      <body name="link2" pos="{pos2}">
        <joint name="j2" type="hinge" axis="0 1 0" armature="{armature}"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="{mass2}"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""
_NUM = st.one_of(st.sampled_from(["0", "1", "-1", "0.3", "1e-9", "1e9", "nan", "inf", "-inf",
                                  "", "x", "1e309"]),
                 st.floats(-10, 10, allow_nan=False).map(lambda v: f"{v:.3g}"))


#: the arm's fields as a valid file has them; an example changes a few (most examples would
#: otherwise be refused for their first odd number, and the runs would go untested)
ARM_DEFAULTS = {"size": "", "pos1": "0 0 0", "pos2": "0.3 0 0", "axis": "0 1 0", "range": "",
                "damping": "0", "armature": "0", "radius": "0.03", "mass1": "1", "mass2": "1"}


@st.composite
def mjcf_arms(draw: Any) -> str:
    """A two-link arm with 0-3 of its numbers random: positions, axis, range, damping,
    armature, masses, radius and ``<size memory>`` (from too small for anything to plenty)."""
    def vec(k: int) -> str:
        return " ".join(draw(_NUM) for _ in range(k))

    fields = dict(ARM_DEFAULTS)
    for key in draw(st.lists(st.sampled_from(sorted(ARM_DEFAULTS)), max_size=3, unique=True)):
        if key == "size":
            memory = draw(st.sampled_from(["100", "800", "2000", "1M", "-5", "x"]))
            fields[key] = f'<size memory="{memory}"/>'
        elif key in ("pos1", "pos2", "axis"):
            fields[key] = vec(3)
        elif key == "range":
            fields[key] = draw(st.sampled_from([f'range="{vec(2)}"', 'range="1 -1"',
                                                'range="-0.1 0.1"']))
        else:
            fields[key] = draw(_NUM)
    return ARM.format(**fields)


@settings(max_examples=min(EXAMPLES, 30), **SETTINGS)
@given(text=mjcf_arms())
def test_fuzz_mjcf_model_files_run_or_one_line(text: str, tmp_path_factory: Any) -> None:
    """``run --robot-file`` of a random MJCF: a run (possibly diverged, with its reason) or
    one line (MuJoCo's refusal, the model check's, a stack too small)."""
    from bench.experiments.scenarios import SCENARIOS
    from bench.robots import ROBOTS

    digest = hashlib.sha256(text.encode()).hexdigest()[:10]
    path = tmp_path_factory.mktemp("mjcf") / f"arm{digest}.xml"
    path.write_text(text)
    before_r, before_s = set(ROBOTS), set(SCENARIOS)
    argv = ["run", "--robot-file", str(path), "--controller", "pd", "--set", "duration=0.05",
            "--json"]
    try:
        _cli_property(argv, call(argv))
    finally:
        for k in set(ROBOTS) - before_r:
            ROBOTS.pop(k)
        for k in set(SCENARIOS) - before_s:
            SCENARIOS.pop(k)


# --- tuning databases ---------------------------------------------------------------------------
def _optuna_like(path: Path) -> None:
    """A small SQLite file with two of Optuna's tables (what the check looks for)."""
    con = sqlite3.connect(path)
    con.executescript("CREATE TABLE studies (study_id INTEGER PRIMARY KEY, study_name TEXT);"
                      "CREATE TABLE trials (trial_id INTEGER PRIMARY KEY, number INTEGER);"
                      "INSERT INTO studies VALUES (1, 's');")
    con.commit()
    con.close()


@st.composite
def tuning_databases(draw: Any) -> tuple[str, bytes, int]:
    """A database damaged at random: truncated, bytes overwritten, text, empty, or only its
    header."""
    kind = draw(st.sampled_from(["truncate", "overwrite", "text", "empty", "header"]))
    return kind, draw(st.binary(min_size=1, max_size=64)), draw(st.integers(0, 4095))


@settings(max_examples=min(EXAMPLES, 60), **SETTINGS)
@given(damage=tuning_databases())
# found by `make fuzz`: a byte in the freelist pointer, which quick_check reports on two lines
@example(damage=("overwrite", b"\x01", 32))
def test_fuzz_tuning_databases_are_checked_in_one_line(damage: tuple[str, bytes, int],
                                                       tmp_path_factory: Any) -> None:
    """``check_database`` of a damaged file: accepted (then it is whole SQLite) or one
    ``ResultsError`` line naming the file; never another exception."""
    from bench.errors import ResultsError
    from bench.studies.optimize_db import check_database

    kind, data, at = damage
    path = tmp_path_factory.mktemp("db") / "kelly.db"
    _optuna_like(path)
    raw = path.read_bytes()
    if kind == "truncate":
        raw = raw[:at]
    elif kind == "overwrite":
        raw = raw[:at] + data + raw[at + len(data):]
    elif kind == "text":
        raw = data.hex().encode()
    elif kind == "empty":
        raw = b""
    else:
        raw = raw[:100] + data
    path.write_bytes(raw)
    try:
        check_database(path)
    except ResultsError as exc:
        msg = str(exc)
        assert "\n" not in msg and str(path) in msg, msg
        return
    if raw:  # accepted: SQLite reads it whole
        con = sqlite3.connect(path)
        try:
            assert con.execute("PRAGMA quick_check").fetchone()[0] == "ok"
        finally:
            con.close()
