"""The tuning database of a study (:mod:`bench.studies.optimize`), checked before Optuna opens
it, and its stored values checked against their runs.

``<out>/tuning/<scenario>/<controller>.db`` is an SQLite file Optuna owns. Before it is given
to Optuna (:func:`check_database`) it must be

- absent or a regular file (a folder, a FIFO or a device is refused: Optuna would fail
  inside SQLAlchemy, or block);
- empty, or an SQLite database (its 16-byte header): text or another format is refused;
- whole (``PRAGMA quick_check``): a truncated or corrupt file is refused;
- not locked by another process (SQLite's lock, waited for :data:`BUSY_TIMEOUT_S`);
- empty of tables, or Optuna's (``studies``, ``version_info``): another program's database
  is never written into.

Each refusal is one line naming the file and the fix (delete it, or use another ``--out``).

A stored trial's value is not trusted either: :func:`stored_value_error` compares it with the
metric of its run (the run cache is verified, :mod:`bench.results.cache`; a run not stored is
simulated again), and a study whose database disagrees with its runs (an edited J_e = −5) is
refused before any trial is added.
"""

from __future__ import annotations

import math
import os
import sqlite3
import stat
from pathlib import Path

from bench.errors import ResultsError

#: SQLite's file header
_MAGIC = b"SQLite format 3\x00"
#: seconds to wait for another process's lock on the database
BUSY_TIMEOUT_S = 2.0
#: tables of an Optuna storage (any two of them identify one)
_OPTUNA_TABLES = frozenset({"studies", "version_info", "trials", "alembic_version"})


def _refuse(path: Path, why: str, fix: str = "delete it to start the study anew "
                                                 "(its trials are lost), or use another --out"
            ) -> ResultsError:
    # SQLite's own texts (quick_check's report) may run over several lines: the error is one
    why = " ".join(why.split())
    return ResultsError(f"tuning database {path}: {why}; {fix}")


def check_database(path: Path) -> None:
    """Refuse a tuning database Optuna must not open (see the module docstring).

    Raises:
        ResultsError: one line naming the file, what is wrong and the fix.
    """
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise _refuse(path, f"cannot be read ({exc.strerror or exc})") from None
    if stat.S_ISDIR(st.st_mode):
        raise _refuse(path, "is a folder, not a database", "remove it or use another --out")
    if not stat.S_ISREG(st.st_mode):
        raise _refuse(path, "is not a regular file (a FIFO or a device)",
                      "remove it or use another --out")
    if st.st_size == 0:
        return  # SQLite makes an empty file a new database
    try:
        with open(path, "rb") as f:
            head = f.read(len(_MAGIC))
    except OSError as exc:
        raise _refuse(path, f"cannot be read ({exc.strerror or exc})") from None
    if head != _MAGIC:
        raise _refuse(path, "is not an SQLite database (text, another format or a "
                            "damaged header)")
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=BUSY_TIMEOUT_S)
        try:
            ok = con.execute("PRAGMA quick_check").fetchone()
            tables = {r[0] for r in con.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'")}
        finally:
            con.close()
    except sqlite3.OperationalError as exc:
        if "locked" in str(exc) or "busy" in str(exc):
            raise _refuse(path, f"locked by another process (waited {BUSY_TIMEOUT_S:g} s)",
                          "wait for it, or use another --out") from None
        raise _refuse(path, f"is damaged (sqlite: {exc})") from None
    except sqlite3.DatabaseError as exc:
        raise _refuse(path, f"is damaged or truncated (sqlite: {exc})") from None
    if not ok or ok[0] != "ok":
        raise _refuse(path, f"is damaged or truncated (quick_check: {ok[0] if ok else '?'})")
    if tables and len(tables & _OPTUNA_TABLES) < 2:
        raise _refuse(path, f"is another program's database (tables {sorted(tables)[:4]}), "
                            f"not an Optuna study", "move it away or use another --out")


def stored_value_error(number: int, stored: float, value: float | None, run_id: str,
                       metric: str) -> str | None:
    """Why a stored trial value disagrees with its run's metric (``None``: it agrees).

    A run is deterministic, so the value agrees to the last bits; a relative tolerance of
    1e-12 allows for nothing but the float text of the database.
    """
    if value is not None and math.isclose(stored, value, rel_tol=1e-12, abs_tol=0.0):
        return None
    got = "no value (diverged or undefined)" if value is None else f"{value:.12g}"
    return f"trial {number} stores {metric} = {stored:.12g} but its run {run_id} gives {got}"


def check_values(path: Path, problems: list[tuple[int, float, float | None, str]],
                 metric: str) -> None:
    """Refuse a database whose stored values disagree with their runs.

    Args:
        path: the database (for the message).
        problems: per stored complete trial: its number, stored value, the metric's value of
            its run (None: no value) and the run id.
        metric: the study's metric.

    Raises:
        ResultsError: the first disagreement, and the fix.
    """
    for number, stored, value, run_id in problems:
        why = stored_value_error(number, stored, value, run_id, metric)
        if why is not None:
            raise _refuse(path, f"{why} (edited, or written by other code)")
