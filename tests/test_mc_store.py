"""Monte Carlo stores (bench.mc.store): rows verified before reuse, damaged ones recomputed
with one line, shrinking keeps finished episodes, SIGKILL then rerun gives an equal table."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest

from bench.mc.schedulers import Serial
from bench.mc.study import run_study

SC = "rt-equivalent-8ms"
CTRL = ["kelly", "computed_torque"]
PERT = ["kelly.gamma_inv=uniform:0.5"]
BASE = {"duration": 1.1}
ROOT = Path(__file__).resolve().parents[1]


class Counting(Serial):
    """A serial scheduler that records the (episode, controller) pairs it runs."""

    def __init__(self):
        self.seen = []

    def map_unordered(self, fn, tasks):
        for t in tasks:
            self.seen.extend((s["episode"], s["controller"]) for s in t)
        return super().map_unordered(fn, tasks)


def _study(out, n=3, sched=None):
    return run_study(SC, CTRL, n, 5, PERT, out, scheduler=sched, overrides=BASE,
                     n_resamples=50)


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    out = _study(tmp_path_factory.mktemp("mc") / "clean")
    return pq.read_table(out / "episodes.parquet")


def _rewrite(out: Path, table: pa.Table) -> None:
    pq.write_table(table, out / "episodes.parquet")


def _set(table: pa.Table, name: str, values) -> pa.Table:
    i = table.schema.get_field_index(name)
    return table.set_column(i, table.schema.field(i), pa.array(values, type=table.schema.field(i).type))


def _zeroed(t):
    col = "rms_error_after_1s[r]"
    return _set(t, col, [0.0, *t.column(col).to_pylist()[1:]])


def _swapped(t):
    c = t.column("controller").to_pylist()
    c[0], c[1] = c[1], c[0]
    return _set(t, "controller", c)


def _dropped(t):
    return t.drop_columns(["rms_error_after_1s[r]"])


def _string_episode(t):
    i = t.schema.get_field_index("episode")
    return t.set_column(i, pa.field("episode", pa.string()), pc.cast(t.column("episode"), pa.string()))


@pytest.mark.parametrize("damage,n_bad", [(_zeroed, 1), (_swapped, 2), (_dropped, 6),
                                          (_string_episode, 6)])
def test_damaged_rows_recomputed_with_one_line(tmp_path, clean, capsys, damage, n_bad):
    out = tmp_path / "s"
    out.mkdir()
    _rewrite(out, damage(clean).replace_schema_metadata(clean.schema.metadata))
    sched = Counting()
    _study(out, sched=sched)
    assert len(sched.seen) == n_bad  # only the damaged rows ran again
    assert pq.read_table(out / "episodes.parquet").equals(clean)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "episodes.parquet" in err[0] and "recomputed" in err[0]
    s = json.loads((out / "summary.json").read_text())
    assert (s["computed"], s["reused"], s["damaged"]) == (n_bad, 6 - n_bad, n_bad)


@pytest.mark.parametrize("content", [b"not a parquet file\n", b"PAR1\x00\x00"])
def test_unreadable_store_rewritten(tmp_path, clean, capsys, content):
    out = tmp_path / "u"
    out.mkdir()
    (out / "episodes.parquet").write_bytes(content)
    _study(out)
    assert pq.read_table(out / "episodes.parquet").equals(clean)
    err = capsys.readouterr().err
    assert "unreadable" in err and "episodes.parquet" in err


def test_shrinking_keeps_finished_episodes(tmp_path, clean):
    out = tmp_path / "k"
    _study(out)
    _study(out, n=1)
    t = pq.read_table(out / "episodes.parquet")
    assert t.equals(clean)  # episodes 1, 2 are still stored
    s = json.loads((out / "summary.json").read_text())
    assert s["n_episodes"] == 1 and s["stored_beyond"] == 4
    assert s["stats"]["controllers"]["kelly"][s["metrics"][0]]["n"] == 1
    sched = Counting()
    _study(out, sched=sched)  # growing again recomputes nothing
    assert sched.seen == []


# the child pauses 0.5 s after each task, so that the kill lands mid-study however fast the
# episodes run (an idle machine finished all of them between two polls)
_CHILD = """
import sys, time
from bench.mc.schedulers import Serial
from bench.mc.study import run_study


class Slow(Serial):
    def map_unordered(self, fn, tasks):
        for item in super().map_unordered(fn, tasks):
            yield item
            time.sleep(0.5)


run_study({sc!r}, {ctrl!r}, {n}, 5, {pert!r}, sys.argv[1], scheduler=Slow(),
          overrides={base!r}, n_resamples=50, batch=1, checkpoint_s=0.0)
"""


def test_sigkill_then_rerun_gives_an_equal_table(tmp_path):
    n = 6
    out = tmp_path / "kill"
    code = _CHILD.format(sc=SC, ctrl=CTRL, n=n, pert=PERT, base=BASE)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-c", code, str(out)], env=env, cwd=ROOT)
    path = out / "episodes.parquet"
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and p.poll() is None:
            # one read of the bytes: the child replaces the file while we poll, and a reader
            # that opens the path twice could see two versions
            if path.exists() and pq.read_table(io.BytesIO(path.read_bytes())).num_rows >= 2:
                break
            time.sleep(0.02)
        assert p.poll() is None, "the study ended before it could be killed"
        os.kill(p.pid, signal.SIGKILL)
    finally:
        p.wait(30)
    rows = pq.read_table(path).num_rows
    assert 2 <= rows < 2 * n and not (out / "summary.json").exists()
    sched = Counting()
    run_study(SC, CTRL, n, 5, PERT, out, scheduler=sched, overrides=BASE, n_resamples=50)
    assert len(sched.seen) == 2 * n - rows  # only the missing rows ran
    fresh = run_study(SC, CTRL, n, 5, PERT, tmp_path / "fresh", overrides=BASE, n_resamples=50)
    assert pq.read_table(path).equals(pq.read_table(fresh / "episodes.parquet"))
