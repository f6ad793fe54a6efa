"""The leaderboard's figure: every law's score with its 95 % CI, one marker per gain policy.

A law whose score has no CI (one episode per cell) is drawn without one.

Laws are sorted by their default-policy rank (best at the top); the reference's score is 1 by
definition (the dashed line); a law without a score (every cell flagged) is left out and its
name says so. Log axis: the score is a geometric mean of ratios.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

#: marker and offset of each policy
STYLE = {"default": ("o", -0.15), "tuned": ("s", 0.15)}


def score_figure(res: dict[str, Any], path: Path) -> Path:
    """Write the figure to ``path`` (PNG) and return it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by = {(s.get("policy", "default"), s["controller"]): s for s in res["scores"]}
    order = [s["controller"] for s in res["scores"] if s.get("policy", "default") == "default"]
    fig, ax = plt.subplots(figsize=(6.5, 0.32 * len(order) + 1.2))
    for pol in res.get("policies_built", ["default"]):
        marker, dy = STYLE.get(pol, ("^", 0.0))
        ys, xs, cys, lo, hi = [], [], [], [], []
        for k, law in enumerate(order):
            s = by.get((pol, law))
            if s is None or s["score"] is None:
                continue
            ys.append(k + dy)
            xs.append(s["score"])
            if s["ci_low"] is not None and s["ci_high"] is not None:
                cys.append(k + dy)
                lo.append(s["ci_low"])
                hi.append(s["ci_high"])
        # the interval as its own segment: a percentile bootstrap interval need not contain
        # the estimate (nor, to the last bit, a zero-width one)
        (line,) = ax.plot(xs, ys, marker, linestyle="none", label=pol)
        ax.hlines(cys, lo, hi, colors=line.get_color(), lw=1.2)
    labels = []
    for law in order:
        s = by[("default", law)]
        n_flag = s["n_diverged"] + s["n_saturated"] + s["n_missing"]
        labels.append(law + (f" ({n_flag} flagged)" if n_flag else ""))
    ax.set_yticks(range(len(order)), labels)
    ax.invert_yaxis()
    ax.axvline(1.0, ls="--", c="0.5", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel(f"score: median {res['metric']} / {res['reference']}'s\n"
                  "(geometric mean over the clean cells; below 1 is better)")
    ax.legend(title="gain policy", fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
