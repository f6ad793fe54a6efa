"""Plots: one style, one place for axis labels and units (python-control style: ``ax=``).

Line conventions follow the report: Kelly solid, Slotine-Li dashed; sweeps use solid, dashed,
dotted for their first, second and third value.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from bench.results import atomic_write_bytes, load_run

#: controller -> (line style, colour)
STYLE = {
    "kelly": ("-", "C0"),
    "slotine_li": ("--", "C1"),
    "pd": (":", "C2"),
    "computed_torque": ("-.", "C3"),
    "aid": ("-", "C4"),
    "aid_svd": ("--", "C5"),
    "slotine_li_svd": ("--", "C6"),
    "slotine_li_int": ("-", "C7"),
    "slotine_li_int_svd": ("--", "C8"),
}
SWEEP_STYLES = ("-", "--", ":", "-.")
PRETTY = {
    "kelly": "R. Kelly",
    "slotine_li": "Slotine-Li",
    "pd": "PD",
    "computed_torque": "computed torque",
    "aid": "AID (orthodox)",
    "aid_svd": "AID (SVD)",
    "slotine_li_svd": "Slotine-Li (SVD)",
    "slotine_li_int": "Slotine-Li int.",
    "slotine_li_int_svd": "Slotine-Li int. (SVD)",
}
#: coordinate or parameter name -> axis label with unit
LABELS = {
    "r": "radius error $r_e$ [m]",
    "phi": r"angle error $\varphi_e$ [rad]",
    "x": "error x-direction [m]",
    "y": "error y-direction [m]",
    "x_motor": "error x-motor [m]",
    "y_motor": "error y-motor [m]",
    "theta1": r"$\hat\theta_1$",
    "theta2": r"$\hat\theta_2$",
    "theta3": r"$\hat\theta_3$",
    "theta4": r"$\hat\theta_4$",
    "theta5": r"$\hat\theta_5$",
}


def axis_label(name: str, unit: str = "") -> str:
    """The y-axis label of a coordinate or parameter (with its unit)."""
    base = LABELS.get(name, name)
    if name.startswith("theta") and unit:
        return f"{base} [{unit}]"
    return base


@dataclass(frozen=True)
class Line:
    """One line of a figure: a stored run, a label and a style (or None: by controller)."""

    run: str
    label: str
    style: str | None = None


def plot_quantity(
    runs: Sequence[tuple[dict[str, Any], Line]], quantity: str, ax: Any = None
) -> Any:
    """Plot an error coordinate (``"error:<i>"``), estimate (``"theta:<i>"``) or desired
    coordinate (``"desired:<i>"``) of several runs on ``ax``; return the figure."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 3.6))
    fig = ax.figure
    kind, _, idx = quantity.partition(":")
    i = int(idx)
    unit = ""
    for data, line in runs:
        t = data["t"]
        if kind == "error":
            y = data["report_desired"][:, i] - data["report"][:, i]
            name = str(data["coords"][i])
        elif kind == "theta":
            y = data["theta"][:, i]
            name = str(data["theta_names"][i])
            unit = _theta_unit(data, i)
        else:
            y = data["report_desired"][:, i]
            name = str(data["coords"][i])
        ls, col = STYLE.get(data["controller"], ("-", None))
        if line.style is not None:
            ls = line.style
        ax.plot(t, y, ls, color=col if line.style is None else None, label=line.label, lw=1.3)
    if kind == "theta" and runs:
        tt = runs[0][0]["theta_true"]
        if i < len(tt):
            ax.axhline(float(tt[i]), color="k", lw=0.6, alpha=0.5, label="true value")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(axis_label(name, unit) if kind != "desired" else f"desired {name}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _theta_unit(data: dict[str, Any], i: int) -> str:
    units = data.get("theta_units")
    return str(units[i]) if units is not None and i < len(units) else ""


def save_figure(fig: Any, path: Path) -> None:
    """Save a figure as PNG atomically and close it."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def show_command(args: Any) -> int:
    """``python -m bench show RUN`` / ``compare A B``: plot stored runs to a PNG."""
    files = [args.run] + ([args.other] if getattr(args, "other", None) else [])
    datas = [load_run(f) for f in files]
    first = datas[0]
    nq, npar = len(first["coords"]), first["theta"].shape[1]
    fig, axes = plt.subplots(nq + npar, 1, figsize=(7, 2.2 * (nq + npar)), sharex=True)
    for k in range(nq):
        plot_quantity([(d, Line(f, f"{d['controller']} ({Path(f).stem})")) for d, f in
                       zip(datas, files, strict=True)], f"error:{k}", ax=axes[k])
    for k in range(npar):
        plot_quantity([(d, Line(f, d["controller"])) for d, f in zip(datas, files, strict=True)],
                      f"theta:{k}", ax=axes[nq + k])
    out = Path(args.out or (Path(files[0]).with_suffix("").as_posix() + "_show.png"))
    save_figure(fig, out)
    print(out)
    return 0


def desired_xy_figure(t: np.ndarray, q: np.ndarray, ax: Any = None) -> Any:
    """Fig. 3.4: the RT robot's desired path in the plane, x = r cos φ, y = r sin φ [m]."""
    if ax is None:
        _, ax = plt.subplots(figsize=(4.5, 4.5))
    ax.plot(q[:, 0] * np.cos(q[:, 1]), q[:, 0] * np.sin(q[:, 1]), "k-")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.figure.tight_layout()
    return ax.figure


os.environ.setdefault("MPLBACKEND", "Agg")
