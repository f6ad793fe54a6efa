"""Monte Carlo inputs refused up front with one line (bench.cli.mc, bench.mc.study,
bench.mc.perturb, bench.mc.schedulers): scheduler addresses that hang or speak another
protocol, seeds and sizes out of range, a statistic no episode has, a held folder."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from bench.cli.main import main
from bench.errors import ConfigError
from bench.mc.schedulers import Dask
from bench.pipeline.lock import FolderLock

SC = "rt-equivalent-8ms"


def _one_line_error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's own refusal
        rc = exc.code  # type: ignore[assignment]
    assert rc == 2
    cap = capsys.readouterr()
    lines = [ln for ln in cap.err.splitlines() if ln.strip()]
    assert len(lines) == 1 and not cap.out, cap.err
    return lines[0]


def _serve(handler) -> Iterator[str]:
    """A TCP server on 127.0.0.1 running ``handler(conn)`` per connection; yields its
    ``tcp://`` address."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    srv.settimeout(0.2)
    stop = threading.Event()
    conns: list[socket.socket] = []

    def loop() -> None:
        while not stop.is_set():
            try:
                conn, _ = srv.accept()
            except OSError:
                continue
            conns.append(conn)
            threading.Thread(target=handler, args=(conn,), daemon=True).start()

    th = threading.Thread(target=loop, daemon=True)
    th.start()
    try:
        yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    finally:
        stop.set()
        th.join(5)
        for c in conns:
            c.close()
        srv.close()


@pytest.fixture
def silent() -> Iterator[str]:
    """Accepts, never answers."""
    yield from _serve(lambda conn: None)


@pytest.fixture
def http() -> Iterator[str]:
    """Answers like an HTTP server (to whatever it is sent, and at once)."""

    def answer(conn: socket.socket) -> None:
        conn.settimeout(5)
        try:
            conn.recv(4096)
            conn.sendall(b"HTTP/1.0 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
        except OSError:
            pass

    yield from _serve(answer)


@pytest.fixture
def banner() -> Iterator[str]:
    """Speaks first, another protocol (like SSH)."""
    yield from _serve(lambda conn: conn.sendall(b"SSH-2.0-OpenSSH_9.6\r\n"))


@pytest.mark.parametrize("server,expect", [("silent", "sent no Dask handshake"),
                                           ("http", "sent no Dask handshake"),
                                           ("banner", "is not a Dask scheduler")])
def test_scheduler_address_fails_within_the_timeout(request, server, expect):
    address = request.getfixturevalue(server)
    t0 = time.monotonic()
    with pytest.raises(ConfigError) as e:
        Dask(address, connect_timeout=1.0)
    assert time.monotonic() - t0 < 5.0
    msg = str(e.value)
    assert address in msg and expect in msg and "\n" not in msg


def test_a_bad_address_fails_before_dask_is_imported(silent):
    """The probe runs before ``import distributed`` (seconds on a loaded machine: the 1 s
    timeout above once took 5.4 s in the 20-times loop), so the time limit is the probe's."""
    code = ("import sys\nfrom bench.errors import ConfigError\n"
            "from bench.mc.schedulers import Dask\n"
            f"try:\n    Dask({silent!r}, connect_timeout=0.5)\n"
            "except ConfigError:\n    print('distributed' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, cwd=Path(__file__).resolve().parents[1],
                         env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])})
    assert out.stdout.strip() == "False", (out.stdout, out.stderr)


def test_cli_scheduler_that_never_answers_is_one_line(silent, capsys, tmp_path, monkeypatch):
    import bench.mc.schedulers as sch

    monkeypatch.setattr(sch, "CONNECT_TIMEOUT", 1.0)
    t0 = time.monotonic()
    err = _one_line_error(["mc", SC, "--controller", "kelly", "--episodes", "2",
                           "--scheduler", silent, "--out", str(tmp_path / "s")], capsys)
    assert time.monotonic() - t0 < 10.0
    assert silent in err and "timeout 1 s" in err


BASE = ["mc", SC, "--controller", "kelly", "--episodes", "2"]


@pytest.mark.parametrize("extra,expect", [
    (["--seed", "-1"], "seed=-1 is out of range"),
    (["--seed", str(2**70)], "seed="),
    (["--episodes", str(10**15)], "episodes=1000000000000000 is out of range"),
    (["--set", "duration=1.0"], "duration=1 s: the study's statistic"),
    (["--set", "duration=0.5"], "give duration >= 1.008"),
])
def test_study_inputs_refused_before_anything_runs(capsys, tmp_path, extra, expect):
    out = tmp_path / "s"
    err = _one_line_error([*BASE, *extra, "--out", str(out)], capsys)
    assert expect in err
    assert not (out / "episodes.parquet").exists()


def test_mc_takes_the_folder_lock(capsys, tmp_path):
    out = tmp_path / "held"
    with FolderLock(out):
        err = _one_line_error([*BASE, "--set", "duration=1.1", "--out", str(out)], capsys)
    assert "in use by another bench process" in err
    assert not (out / "episodes.parquet").exists()


@pytest.mark.parametrize("pert,expect", [
    (["plant.payload=uniform:0.5"], "would draw 0 in every episode"),
    (["theta0_fraction=normal:0.1"], "would draw 0 in every episode"),
    (["seed=uniform:0.5"], "would draw 0 in every episode"),
    (["lambda=uniform:0.1", "kelly.lambda=uniform:0.2"],
     "kelly.lambda: the same key as perturbation lambda"),
    (["kelly.lambda=uniform:0.1", "lambda=abs-uniform:1:2"],
     "lambda: the same key as perturbation kelly.lambda"),
    # a key of the runs whose stated support leaves its range: refused before any episode,
    # as a range (not as "not a key"), at the end it reaches
    (["theta0_fraction=abs-uniform:20:30"], r"draws values the key refuses \(theta0_fraction=25"),
    (["theta0_fraction=abs-uniform:5:15"], r"reaches 15.0, which the key refuses"),
    (["plant.mass=choice:[1, -1]"], r"reaches -1, which the key refuses"),
])
def test_perturbations_that_cannot_act_are_refused(pert, expect):
    from bench.mc.study import episode_specs

    with pytest.raises(ConfigError, match=expect):
        episode_specs(SC, ["kelly"], [], 0, pert, {})


def test_relative_perturbation_of_a_nonzero_key_is_accepted():
    from bench.mc.study import episode_specs

    (spec,) = episode_specs(SC, ["kelly"], [0], 0, ["kelly.lambda=uniform:0.1"], {})
    assert spec["draw"]["kelly.lambda"] != 0


@pytest.mark.parametrize("ts", [0.008, 0.003, 0.007, 0.016])
def test_the_duration_the_refusal_names_gives_the_statistic(ts):
    """The duration the message suggests has a sample at t >= 1 s (checked on the grid the
    loop steps), and is refused one period shorter."""
    import re

    from bench.mc.study import check_statistic

    over = {"control_period": ts, "physics_dt": ts / 2}
    with pytest.raises(ConfigError) as e:
        check_statistic(SC, ["kelly"], {**over, "duration": 0.9})
    suggested = float(re.search(r"give duration >= ([0-9.]+)", str(e.value)).group(1))
    check_statistic(SC, ["kelly"], {**over, "duration": suggested})
    with pytest.raises(ConfigError):
        check_statistic(SC, ["kelly"], {**over, "duration": suggested - ts})
