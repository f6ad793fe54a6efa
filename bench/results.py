"""Results on disk, written atomically (temp file in the same folder, then ``os.replace``).

Layout of a results folder::

    results/
      metrics.json, metrics.csv     one row per run
      runs/<run_id>.npz             time series (t, q, qd, desired, tau, theta, report, ...)
      runs/<run_id>.json            the run's metrics and full configuration
      figures/fig_<n>.png           figures mirroring the report's
      claims.json                   claim verdicts
      report.md, report.html        the reproduction report
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from bench.harness import Episode


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def write_json(path: Path, obj: Any) -> None:
    """Write JSON atomically."""
    atomic_write_text(path, json.dumps(obj, indent=1, default=_default) + "\n")


def _default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(type(o))


def save_episode(path: Path, ep: Episode) -> None:
    """Store an episode's time series as ``.npz`` (atomically)."""
    buf = io.BytesIO()
    np.savez_compressed(
        buf,
        t=ep.t,
        q=ep.q,
        qd=ep.qd,
        q_hat=ep.q_hat,
        qd_hat=ep.qd_hat,
        desired=ep.ref_q,
        desired_qd=ep.ref_qd,
        tau=ep.u,
        theta=ep.theta,
        theta_true=ep.theta_true,
        report=ep.report,
        report_desired=ep.report_d,
        qpos=ep.qpos,
        coords=np.array(ep.coords),
        theta_names=np.array(ep.theta_names),
        theta_units=np.array(ep.theta_units),
        controller=np.array(ep.controller),
        config=np.array(json.dumps(ep.config)),
    )
    atomic_write_bytes(path, buf.getvalue())


def load_run(path: str | Path) -> dict[str, Any]:
    """Load a stored run (``.npz``) as a dictionary of arrays (config parsed)."""
    with np.load(path, allow_pickle=False) as z:
        out = {k: z[k] for k in z.files}
    out["config"] = json.loads(str(out["config"]))
    out["controller"] = str(out["controller"])
    return out


def write_metrics(folder: Path, rows: Iterable[dict[str, Any]]) -> None:
    """Write ``metrics.json`` and ``metrics.csv`` (lists flattened per coordinate)."""
    rows = list(rows)
    write_json(folder / "metrics.json", rows)
    flat = []
    for r in rows:
        f: dict[str, Any] = {}
        for k, v in r.items():
            if isinstance(v, list) and k not in ("coords", "units", "theta_names"):
                names = r["theta_names"] if k.startswith("theta") else r["coords"]
                if k in ("rms_effort", "chatter"):
                    names = [f"u{i + 1}" for i in range(len(v))]
                for name, x in zip(names, v, strict=False):
                    f[f"{k}[{name}]"] = x
            elif isinstance(v, list):
                f[k] = " ".join(map(str, v))
            else:
                f[k] = v
        flat.append(f)
    cols: list[str] = []
    for f in flat:
        cols += [c for c in f if c not in cols]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols)
    w.writeheader()
    w.writerows(flat)
    atomic_write_text(folder / "metrics.csv", buf.getvalue())


def config_hash(cfg: dict[str, Any], controller: str, version: str) -> str:
    """Hash of the full configuration, the controller and the code version (cache key)."""
    blob = json.dumps({"cfg": cfg, "controller": controller, "version": version}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


#: modules that only present results (claims, report, plots, video, perf): editing them does
#: not change a run, so it does not invalidate the cache
PRESENTATION = frozenset(
    f"bench/{m}.py"
    for m in ("claims", "report", "report_text", "figures", "plots", "video", "video_cli", "perf")
)


def code_version() -> str:
    """Hash of the source files that determine results (Python, MJCF)."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for sub in ("bench", "controllers", "mjcf"):
        for p in sorted((root / sub).rglob("*")):
            rel = p.relative_to(root).as_posix()
            if p.suffix in (".py", ".xml") and p.is_file() and rel not in PRESENTATION:
                h.update(rel.encode())
                h.update(p.read_bytes())
    return h.hexdigest()[:16]
