"""``python -m bench video``: run a scenario and render it headless through EGL.

``MUJOCO_GL=egl`` is set here before MuJoCo is imported (this module imports nothing that
imports MuJoCo before :func:`bench.video.ensure_egl`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from bench.video import check_egl, ensure_egl

#: robot -> fixed camera of its scene files
CAMERAS = {"rt_robot": "overview", "xy_table": "overview"}


def desired_world_path(plant: Any, ref_q: Any, n_points: int = 300) -> Any:
    """World positions of the ``ee`` site along the desired trajectory (N × 3) [m]."""
    import mujoco
    import numpy as np

    m = plant.model
    d = mujoco.MjData(m)
    sid = m.site("ee").id
    idx = np.linspace(0, len(ref_q) - 1, min(n_points, len(ref_q))).astype(int)
    pts = []
    for i in idx:
        plant.reset(d, ref_q[i], np.zeros_like(ref_q[i]))
        pts.append(d.site_xpos[sid].copy())
    return np.array(pts)


def video_command(args: Any) -> int:
    """Render one controller (or two side by side with ``--compare``) on a scenario."""
    ensure_egl()
    check_egl()
    from tqdm import tqdm

    import controllers
    from bench.__main__ import _overrides
    from bench.harness import run_episode
    from bench.robots import get_robot
    from bench.scenarios import get_scenario
    from bench.video import render_episode, render_side_by_side

    sc = get_scenario(args.scenario)
    names = [args.controller] + ([args.compare] if args.compare else [])
    for c in names:
        controllers.get(c)
    eps = [run_episode(sc.effective(_overrides(args), c), c) for c in names]
    cfg = eps[0].config
    robot = get_robot(cfg["robot"])
    plant = robot.plant(cfg)
    path = desired_world_path(plant, eps[0].ref_q)
    out = Path(args.out or f"results/videos/{sc.name}__{'_vs_'.join(names)}.mp4")
    bar = tqdm(desc=f"video {out.name}", unit="frame", disable=True if args.quiet else None)

    def progress(i: int, total: int) -> None:
        bar.total = total
        bar.n = i
        bar.refresh()

    common = dict(camera=CAMERAS[cfg["robot"]], width=args.width, height=args.height,
                  shadows=args.shadows, fps=args.fps, desired_path=path, progress=progress)
    if len(eps) == 1:
        render_episode(plant.model, eps[0].qpos, eps[0].t, out, label=names[0], **common)
    else:
        render_side_by_side(plant.model, eps[0].qpos, eps[1].qpos, eps[0].t, out,
                            labels=(names[0], names[1]), times_right=eps[1].t, **common)
    bar.close()
    print(out)
    return 0
