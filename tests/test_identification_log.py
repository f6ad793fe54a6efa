"""The identification log (:mod:`bench.identification.log`) and its processing
(:mod:`bench.identification.processing`): CSV round trip with irregular timestamps, the
one-line errors of bad logs, the stored-run reader, and the processing's closed forms (a
Savitzky-Golay derivative of a cubic is exact; zero-phase filtering does not delay a slow
sinusoid)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bench.identification.log import Log, LogError, read_csv, read_log, read_npz, write_csv
from bench.identification.processing import Processing, process


def _log(T: int = 400, n: int = 2, rate: float = 1000.0, jitter: float = 0.0) -> Log:
    rng = np.random.default_rng(0)
    t = np.arange(T) / rate + rng.uniform(-jitter, jitter, T) / rate
    t[0] = 0.0
    q = np.column_stack([np.sin(t * (j + 1)) for j in range(n)])
    dq = np.column_stack([(j + 1) * np.cos(t * (j + 1)) for j in range(n)])
    return Log(t, q, dq, q + 0.1 * dq, "test")


def test_csv_round_trip_irregular(tmp_path: Path) -> None:
    log = _log(jitter=0.3)
    p = tmp_path / "log.csv"
    write_csv(p, log)
    back = read_log(p)
    for a, b in ((log.t, back.t), (log.q, back.q), (log.dq, back.dq), (log.tau, back.tau)):
        np.testing.assert_array_equal(a, b)
    assert back.n == 2


def test_csv_columns_in_any_order(tmp_path: Path) -> None:
    p = tmp_path / "log.csv"
    p.write_text("tau1,q1,extra,dq1,t\n1,2,9,3,0\n4,5,9,6,0.1\n7,8,9,9,0.2\n", "utf-8")
    log = read_csv(p)
    np.testing.assert_array_equal(log.q[:, 0], [2, 5, 8])
    np.testing.assert_array_equal(log.tau[:, 0], [1, 4, 7])
    np.testing.assert_array_equal(log.t, [0, 0.1, 0.2])


@pytest.mark.parametrize(("text", "needle"), [
    ("q1,dq1,tau1\n1,2,3\n", "no column 't'"),
    ("t,q1,q2,dq1,dq2,tau1\n" + "0,1,1,1,1,1\n" * 3, "missing column(s) tau2"),
    ("t,q1,dq1,tau1\n0,1,1,1\n0.2,1,1,1\n0.1,1,1,1\n", "not strictly increasing at sample 2"),
    ("t,q1,dq1,tau1\n0,1,1,1\n0.1,nan,1,1\n0.2,1,1,1\n", "q is not finite (NaN or inf) at sample 1"),
    ("t,q1,dq1,tau1\n0,1,1,1\n0.1,x,1,1\n0.2,1,1,1\n", "not a number"),
    ("t,q1,dq1,tau1\n0,1,1,1\n", "at least 3 samples"),
    ("t,a,b\n0,1,1\n1,1,1\n2,1,1\n", "no joint columns"),
    ("t,q1,dq1,tau1\n\n", "a header and no samples"),
])
def test_bad_csv_one_line(tmp_path: Path, text: str, needle: str) -> None:
    p = tmp_path / "bad.csv"
    p.write_text(text, "utf-8")
    with pytest.raises(LogError) as exc:
        read_csv(p)
    assert needle in str(exc.value) and "\n" not in str(exc.value)


def test_a_binary_file_named_csv_is_one_line(tmp_path: Path) -> None:
    p = tmp_path / "log.csv"
    p.write_bytes(b"\x00\xff\xfe" * 100)
    with pytest.raises(LogError, match=r"not a text CSV file \(byte 1 is not UTF-8\)") as exc:
        read_csv(p)
    assert "\n" not in str(exc.value)


def test_wrong_joint_count_and_suffix(tmp_path: Path) -> None:
    with pytest.raises(LogError, match="the log has 2 joints, robot puma560 has 6"):
        _log().check_joints(6, "puma560")
    with pytest.raises(LogError, match=r"must be a \.csv or a stored run \.npz"):
        read_log(tmp_path / "log.txt")


def test_read_npz_stored_run(tmp_path: Path) -> None:
    log = _log()
    p = tmp_path / "run.npz"
    np.savez(p, t=log.t, q=log.q, qd=log.dq, tau=log.tau, config=np.array(json.dumps({})),
             controller=np.array("pd"))
    back = read_npz(p)
    np.testing.assert_array_equal(back.dq, log.dq)
    np.savez(p, t=log.t, q=log.q, config=np.array(json.dumps({})), controller=np.array("pd"))
    with pytest.raises(LogError, match="missing qd, tau"):
        read_npz(p)


def test_split() -> None:
    fit, val = _log().split(0.25)
    assert len(fit.t) == 300 and len(val.t) == 100 and val.t[0] > fit.t[-1]
    with pytest.raises(LogError, match="expected a fraction"):
        _log().split(1.5)


def test_processing_exact_on_a_cubic() -> None:
    """Savitzky-Golay (cubic) differentiates a cubic velocity exactly; without filter and
    decimation the grid is the log's."""
    t = np.arange(2001) / 1000.0
    dq = (t**3 - t)[:, None]
    log = Log(t, np.zeros_like(dq), dq, np.zeros_like(dq), "cubic")
    s = process(log, Processing(cutoff=None, decimated_rate=None))
    np.testing.assert_allclose(s.ddq[:, 0], 3 * s.t**2 - 1, atol=1e-9)
    assert s.rate == pytest.approx(1000.0)


def test_processing_zero_phase_and_decimation() -> None:
    """A 0.5-Hz sine through the 10-Hz zero-phase low-pass keeps its phase (gain 1 to 1e-4,
    no delay); decimation to 100 Hz keeps every 10th sample."""
    t = np.arange(20001) / 1000.0
    w = 2 * np.pi * 0.5
    q = np.sin(w * t)[:, None]
    log = Log(t, q, w * np.cos(w * t)[:, None], q, "sine")
    s = process(log)
    assert s.rate == pytest.approx(100.0)
    np.testing.assert_allclose(s.q[:, 0], np.sin(w * s.t), atol=1e-4)
    np.testing.assert_allclose(s.ddq[:, 0], -w**2 * np.sin(w * s.t), atol=1e-3)
    np.testing.assert_array_equal(s.tau_raw, s.tau)  # the torque is not filtered by default


def test_processing_bad_options() -> None:
    with pytest.raises(LogError, match="not below the Nyquist"):
        process(_log(T=4000), Processing(cutoff=600.0, decimated_rate=None))
    with pytest.raises(LogError, match="needs a low-pass"):
        process(_log(T=4000), Processing(cutoff=None))
    with pytest.raises(Exception, match="cutoff=-1"):
        Processing(cutoff=-1.0)
