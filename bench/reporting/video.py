"""Headless MP4 rendering of recorded episodes through EGL.

The renderer is independent of the rest of the harness: it takes a model and a recorded joint
trajectory and writes an H.264 MP4 (yuv420p) showing the scene from a fixed camera of the scene
file, the desired path as a polyline in the scene, the actual path of a site as a trace, and the
time and controller name burned into the image. Given the desired position over time
(``desired_track``), each panel also gets a magnified error inset with a scale bar in mm
(:mod:`bench.reporting.video_inset`): the XY-table's millimetre errors are below a pixel in
the scene.

MuJoCo chooses its OpenGL backend when it is imported (``MUJOCO_GL``). A command that renders
must therefore call :func:`ensure_egl` before anything imports ``mujoco``, then :func:`check_egl`
to turn a missing EGL driver into one readable :class:`~bench.errors.RenderError` line::

    from bench.reporting import video

    video.ensure_egl()  # before the harness imports mujoco
    video.check_egl()
    ...
    video.render_episode(model, qpos, times, "out.mp4", camera="top", label="Kelly")

On a CPU-only machine EGL runs through Mesa llvmpipe (640 x 480 without shadows: a few ms per
frame; shadows cost several times more). This module does not import ``mujoco`` at import time.

The MP4 is written to a temporary file next to the output and moved into place at the end; an
error or Ctrl-C removes it. Only a render killed outright (SIGKILL) leaves it behind, and the
next render of the same output removes it (:func:`remove_stale_temporaries`).
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType, TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from bench.errors import ConfigError, OutOfRangeError, RenderError, UnknownNameError
from bench.reporting import video_inset as inset_mod

if TYPE_CHECKING:
    import mujoco

__all__ = [
    "DEFAULT_FPS",
    "EGL_FIX_HINT",
    "ProgressCallback",
    "check_egl",
    "ensure_egl",
    "frame_times",
    "nearest_indices",
    "remove_stale_temporaries",
    "render_episode",
    "render_side_by_side",
]

ProgressCallback = Callable[[int, int], None]
"""Called as ``progress(frames_done, frames_total)`` after every written frame."""

DEFAULT_FPS = 30.0
"""Default video frame rate [frames/s]."""

EGL_FIX_HINT = (
    "install an EGL driver: on Debian/Ubuntu `apt-get install libegl1 libegl-mesa0 "
    "libgl1-mesa-dri` (Mesa, works without a GPU), or on an NVIDIA GPU the driver's "
    "libEGL_nvidia (Debian libegl-nvidia0, Ubuntu libnvidia-gl-<version>); "
    "PyOpenGL must be installed (`pip install pyopengl`)"
)
"""How to fix a missing EGL, appended to every EGL :class:`RenderError`."""

DESIRED_RGBA = (0.10, 0.85, 0.25, 1.0)
"""Colour of the desired path (green)."""
TRACE_RGBA = (1.00, 0.45, 0.05, 1.0)
"""Colour of the actual path trace (orange)."""

# Each line geom costs ~5 µs in Python and ~8 µs in mjr_render (llvmpipe); ~1000 lines double
# the frame time. 1 % of the extent gives ~220 segments per circle, smooth at 640 x 480.
_MAX_PATH_SEGMENTS = 300
_MAX_TRACE_SEGMENTS = 500
_MAX_TRAIL_SEGMENTS = 1500  # error trail of the inset (Pillow draws it, not MuJoCo)
_MAX_TRACE_SAMPLES = 4000  # site positions computed per episode (uniform in sample index)
_SEGMENT_TOL = 1e-2  # minimum polyline segment length, relative to the path's extent [-]
_TRACE_LIFT = 3e-3  # fraction of the distance to the camera the trace is drawn nearer [-]
_CRF = 20  # libx264 constant rate factor (0 lossless .. 51 worst)
_EGL_MODULE = "mujoco.egl"


# --------------------------------------------------------------------------------------------
# EGL set-up


def ensure_egl() -> None:
    """Select MuJoCo's EGL backend, or check that it was selected.

    Sets ``MUJOCO_GL=egl`` and ``PYOPENGL_PLATFORM=egl`` when ``mujoco`` has not been imported
    yet. If it has, verifies that it was imported with the EGL backend.

    Raises:
        RenderError: ``mujoco`` was already imported with another OpenGL backend.
    """
    mj = sys.modules.get("mujoco")
    if mj is None:
        os.environ["MUJOCO_GL"] = "egl"
        os.environ["PYOPENGL_PLATFORM"] = "egl"
        return
    backend = _backend_of(mj)
    if backend != "egl":
        raise RenderError(
            f"mujoco was imported with the {backend} OpenGL backend "
            f"(MUJOCO_GL={os.environ.get('MUJOCO_GL', '<unset>')!r}); set MUJOCO_GL=egl before "
            "mujoco is imported (call bench.reporting.video.ensure_egl() first)"
        )


def _backend_of(mj: ModuleType) -> str:
    """Name of the OpenGL backend an imported ``mujoco`` uses ("egl", "glfw", ...)."""
    cls = getattr(mj, "GLContext", None)
    if cls is None:
        return "disabled"
    module = getattr(cls, "__module__", "")
    if module == _EGL_MODULE or module.startswith(_EGL_MODULE + "."):
        return "egl"
    if cls.__name__ == "_MissingGLContext":
        # The backend's import failed (e.g. no libEGL or no PyOpenGL); check_egl reports it.
        gl_mod = sys.modules.get("mujoco.rendering.classic.gl_context")
        return str(getattr(gl_mod, "_MUJOCO_GL", os.environ.get("MUJOCO_GL", ""))) or "glfw"
    return module.rsplit(".", 1)[-1] or "unknown"


def _egl_error(exc: BaseException) -> RenderError:
    """One-line :class:`RenderError` for a failed EGL initialisation."""
    cause = " ".join(str(exc).split())
    if len(cause) > 160:
        cause = cause[:157] + "..."
    return RenderError(f"EGL could not be initialised ({type(exc).__name__}: {cause}); {EGL_FIX_HINT}")


def _mujoco() -> ModuleType:
    """Import ``mujoco`` with the EGL backend.

    Raises:
        RenderError: ``mujoco`` uses another backend.
    """
    ensure_egl()
    import mujoco

    return mujoco


def check_egl() -> None:
    """Create and use a tiny off-screen renderer to prove EGL works.

    Raises:
        RenderError: One line saying EGL could not be initialised and how to fix it (or that
            ``mujoco`` was imported with another backend).
    """
    mujoco = _mujoco()
    try:
        model = mujoco.MjModel.from_xml_string(
            "<mujoco><worldbody><geom type='sphere' size='0.1'/></worldbody></mujoco>"
        )
        with mujoco.Renderer(model, 16, 16) as renderer:
            renderer.update_scene(mujoco.MjData(model))
            renderer.render()
    except Exception as exc:  # any failure of the GL stack means "no EGL"
        raise _egl_error(exc) from exc


# --------------------------------------------------------------------------------------------
# Frame selection


def frame_times(t_start: float, t_end: float, fps: float = DEFAULT_FPS) -> NDArray[np.float64]:
    """Times of the video frames covering ``[t_start, t_end]``.

    Args:
        t_start: Time of the first frame [s].
        t_end: Last time to cover [s]; the last frame is at or (by < 1 µs) before it.
        fps: Frame rate [frames/s], > 0.

    Returns:
        Frame times ``t_start + k / fps`` [s], shape (n,), n >= 1.
    """
    if not fps > 0:
        raise OutOfRangeError("fps", fps, "> 0")
    n = int(np.floor((t_end - t_start) * fps + 1e-6)) + 1
    return t_start + np.arange(max(n, 1), dtype=np.float64) / fps


def nearest_indices(times: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.intp]:
    """Index of the sample nearest to each query time (clipped to the series).

    Args:
        times: Sample times, non-decreasing [s], shape (T,).
        t: Query times [s], shape (n,).

    Returns:
        Indices into ``times``, shape (n,).
    """
    times = np.asarray(times, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    hi = np.clip(np.searchsorted(times, t, side="left"), 0, len(times) - 1)
    lo = np.clip(hi - 1, 0, len(times) - 1)
    pick_lo = np.abs(t - times[lo]) <= np.abs(times[hi] - t)
    return np.where(pick_lo, lo, hi).astype(np.intp)


# --------------------------------------------------------------------------------------------
# Geometry helpers


def _decimate(points: NDArray[np.float64], tol: float, max_segments: int) -> NDArray[np.intp]:
    """Indices of a polyline's points kept so segments are >= ``tol`` long and few enough.

    Args:
        points: Polyline vertices [m], shape (K, 3).
        tol: Minimum arc length between kept points [m].
        max_segments: Upper bound on the kept segments.

    Returns:
        Increasing indices into ``points``; the first and last point are always kept.
    """
    k = len(points)
    if k <= 2:
        return np.arange(k, dtype=np.intp)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    if tol > 0:
        bins = np.floor(s / tol)
        keep = np.concatenate([[True], np.diff(bins) > 0])
    else:
        keep = np.ones(k, dtype=bool)
    keep[-1] = True
    idx = np.flatnonzero(keep)
    if len(idx) - 1 > max_segments:
        sel = np.unique(np.linspace(0, len(idx) - 1, max_segments + 1).round().astype(np.intp))
        idx = idx[sel]
    return idx.astype(np.intp)


def _extent(points: NDArray[np.float64]) -> float:
    """Diagonal of the bounding box of a point set [m], shape (K, 3)."""
    if len(points) == 0:
        return 0.0
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


_Z3 = np.zeros(3)
_I9 = np.eye(3).ravel()


def _add_polyline(
    mujoco: ModuleType,
    scene: mujoco.MjvScene,
    points: NDArray[np.float64],
    rgba: NDArray[np.float32],
    width: float,
) -> None:
    """Append a polyline of line geoms to a scene (as many segments as ``maxgeom`` allows).

    Args:
        mujoco: The ``mujoco`` module.
        scene: Scene after ``mjv_updateScene``.
        points: Vertices in world coordinates [m], C-contiguous, shape (K, 3).
        rgba: Colour, shape (4,).
        width: Line width [px].
    """
    line = mujoco.mjtGeom.mjGEOM_LINE
    n = min(len(points) - 1, scene.maxgeom - scene.ngeom)
    for j in range(n):
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, line, _Z3, _Z3, _I9, rgba)
        mujoco.mjv_connector(geom, line, width, points[j], points[j + 1])
        scene.ngeom += 1


# --------------------------------------------------------------------------------------------
# Text overlay


def _font(size: int) -> Any:
    """Matplotlib's DejaVu Sans at ``size`` px for Pillow (else Pillow's own font)."""
    from PIL import ImageFont

    try:
        import matplotlib

        font_file = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"
        return ImageFont.truetype(str(font_file), size)
    except Exception:  # matplotlib or its font missing: Pillow's own font
        return ImageFont.load_default(size)


class _Overlay:
    """Burns text (label, time, legend) into RGB frames with Pillow (a dependency of imageio)."""

    def __init__(self, height: int) -> None:
        self.size = max(9, round(0.042 * height))
        self.pad = max(2, self.size // 4)
        self.font: Any = _font(self.size)
        #: height a text row (label, time, legend) takes from the frame edge [px]
        self.row = self.size + 5 * self.pad

    def apply(
        self,
        frame: NDArray[np.uint8],
        label: str,
        time_s: float,
        legend: Sequence[tuple[str, tuple[float, float, float, float]]],
        extra: Callable[[Any], None] | None = None,
    ) -> NDArray[np.uint8]:
        """Draw the overlays.

        Args:
            frame: RGB image, shape (H, W, 3).
            label: Top-left text (controller name); skipped if empty.
            time_s: Time shown top-right [s].
            legend: Bottom-left entries ``(text, rgba)`` (rgba in 0..1).
            extra: Draws more into the ``PIL.Image`` first (the error inset), or ``None``.

        Returns:
            A new RGB image with the text burned in, shape (H, W, 3).
        """
        from PIL import Image, ImageDraw

        img = Image.fromarray(frame)
        if extra is not None:
            extra(img)
        draw = ImageDraw.Draw(img, "RGBA")
        h, w = frame.shape[:2]
        p = self.pad

        def box(x: float, y: float, text: str, fill: tuple[int, int, int]) -> float:
            left, top, right, bottom = draw.textbbox((x, y), text, font=self.font)
            draw.rectangle((left - p, top - p, right + p, bottom + p), fill=(0, 0, 0, 150))
            draw.text((x, y), text, font=self.font, fill=fill)
            return right + 3 * p

        white = (255, 255, 255)
        if label:
            box(2 * p, 2 * p, label, white)
        t_text = f"t = {time_s:.2f} s"
        t_width = draw.textlength(t_text, font=self.font)
        box(w - 2 * p - t_width, 2 * p, t_text, white)
        x: float = 2 * p
        y: float = h - 2 * p - self.size
        for text, rgba in legend:
            fill = (round(255 * rgba[0]), round(255 * rgba[1]), round(255 * rgba[2]))
            x = box(x, y, "\u2014 " + text, fill)
        return np.asarray(img, dtype=np.uint8)


# --------------------------------------------------------------------------------------------
# MP4 writer


_STALE_AGE_S = 3600.0  # a temporary file of the old naming untouched this long is stale [s]


def _tmp_prefix(out_path: Path, pid: int) -> str:
    return f".{out_path.stem}.pid{pid}."


def _pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists on this machine."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # PermissionError: it exists, it is someone else's
        return True
    return True


def remove_stale_temporaries(out_path: str | os.PathLike[str]) -> list[Path]:
    """Remove temporary files a killed render of ``out_path`` left behind; return them.

    A render writes ``.<stem>.pid<PID>.<random>.tmp.mp4`` next to its output and removes it
    when it ends, also on an error or Ctrl-C. Only a process killed outright (SIGKILL, power
    loss) leaves one; it is removed here when its process no longer exists (on this machine:
    a folder shared by several machines may hold a live render of another one with the same
    PID, whose file is then kept). Files of an older naming without the PID are removed when
    untouched for an hour.
    """
    import re
    import time

    out = Path(out_path)
    folder = out.parent if str(out.parent) else Path(".")
    stem = re.escape(out.stem)
    with_pid = re.compile(rf"\.{stem}\.pid(\d+)\.[^./]+\.tmp\.mp4")
    old = re.compile(rf"\.{stem}\.[^./]+\.tmp\.mp4")
    removed: list[Path] = []
    try:
        entries = list(folder.iterdir())
    except OSError:
        return removed
    now = time.time()
    for p in entries:
        m = with_pid.fullmatch(p.name)
        try:
            if m is not None:
                stale = int(m.group(1)) != os.getpid() and not _pid_alive(int(m.group(1)))
            elif old.fullmatch(p.name) is not None:
                stale = now - p.stat().st_mtime > _STALE_AGE_S
            else:
                continue
            if stale and p.is_file():
                p.unlink()
                removed.append(p)
        except OSError:  # gone meanwhile, or not ours to remove
            continue
    return removed


class _Mp4Writer:
    """H.264/yuv420p MP4 writer (imageio-ffmpeg) that replaces ``out_path`` atomically.

    The frames go to a temporary file next to ``out_path`` (see
    :func:`remove_stale_temporaries`), moved into place when the writer closes without an
    error and removed in every other case (an exception, Ctrl-C).
    """

    def __init__(self, out_path: Path, width: int, height: int, fps: float) -> None:
        self.out_path, self.size, self.fps = out_path, (width, height), fps
        self._tmp: Path | None = None
        self._gen: Any = None

    def __enter__(self) -> _Mp4Writer:
        import imageio_ffmpeg

        self.out_path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(self.out_path)
        try:
            fd, tmp = tempfile.mkstemp(dir=self.out_path.parent,
                                       prefix=_tmp_prefix(self.out_path, os.getpid()),
                                       suffix=".tmp.mp4")
            self._tmp = Path(tmp)
            os.close(fd)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(self._tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the usual mode
            self._gen = imageio_ffmpeg.write_frames(
                str(self._tmp),
                self.size,
                fps=self.fps,
                codec="libx264",
                pix_fmt_in="rgb24",
                pix_fmt_out="yuv420p",
                quality=None,
                macro_block_size=2,
                ffmpeg_log_level="error",
                output_params=["-crf", str(_CRF), "-movflags", "+faststart"],
            )
            self._gen.send(None)
        except BaseException:
            self._cleanup(abort=True)
            raise
        return self

    def write(self, frame: NDArray[np.uint8]) -> None:
        """Append one RGB frame, shape (height, width, 3)."""
        self._gen.send(np.ascontiguousarray(frame, dtype=np.uint8))

    def _cleanup(self, abort: bool) -> None:
        """Stop ffmpeg (if started; killed when ``abort``) and remove the temporary file."""
        gen, self._gen = self._gen, None
        try:
            if gen is not None and abort:
                try:  # imageio-ffmpeg kills ffmpeg at once on a BaseException
                    gen.throw(_Abort())
                except (_Abort, StopIteration):
                    pass
            elif gen is not None:
                gen.close()
        finally:
            if self._tmp is not None and self._tmp.exists():
                self._tmp.unlink()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        assert self._tmp is not None
        try:
            if exc_type is None:
                gen, self._gen = self._gen, None
                gen.close()  # ffmpeg finishes the file
                os.replace(self._tmp, self.out_path)
        finally:
            self._cleanup(abort=exc_type is not None)


class _Abort(BaseException):
    """Thrown into the frame writer to stop ffmpeg without finishing the file."""


# --------------------------------------------------------------------------------------------
# Rendering


@dataclass
class _Episode:
    """One recorded episode, validated and prepared for drawing."""

    qpos: NDArray[np.float64]  # (T, nq) [rad or m]
    times: NDArray[np.float64]  # (T,) [s]
    act: NDArray[np.float64] | None  # (T, na)
    label: str
    trace: NDArray[np.float64] | None = None  # (K, 3) site positions [m]
    trace_idx: NDArray[np.intp] | None = None  # (K,) sample index of each trace point
    desired: NDArray[np.float64] | None = None  # (T, 3) desired site position per sample [m]
    trail: NDArray[np.float64] | None = None  # (K2, 2) error trace in the inset [px]
    trail_idx: NDArray[np.intp] | None = None  # (K2,) sample index of each trail point


def _episode(
    model: mujoco.MjModel,
    qpos: NDArray[np.float64],
    times: NDArray[np.float64],
    act: NDArray[np.float64] | None,
    label: str,
    name: str,
) -> _Episode:
    """Validate a recorded episode; cut it before the first non-finite state."""
    qpos = np.asarray(qpos, dtype=np.float64)
    times = np.asarray(times, dtype=np.float64)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq:
        raise ConfigError(f"{name}: qpos must have shape (T, {model.nq}), got {qpos.shape}")
    if times.shape != (len(qpos),):
        raise ConfigError(f"{name}: times must have shape ({len(qpos)},), got {times.shape}")
    if len(times) == 0:
        raise ConfigError(f"{name}: the episode is empty")
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) < 0):
        raise ConfigError(f"{name}: times must be finite and non-decreasing")
    if act is not None:
        act = np.asarray(act, dtype=np.float64)
        if act.shape != (len(qpos), model.na):
            raise ConfigError(f"{name}: act must have shape ({len(qpos)}, {model.na}), got {act.shape}")
    finite = np.all(np.isfinite(qpos), axis=1)
    if act is not None:
        finite &= np.all(np.isfinite(act), axis=1)
    n = len(qpos) if finite.all() else int(np.argmin(finite))
    if n == 0:
        raise ConfigError(f"{name}: the first state is not finite")
    return _Episode(qpos[:n], times[:n], None if act is None else act[:n], label)


def _set_state(mujoco: ModuleType, model: mujoco.MjModel, data: mujoco.MjData, ep: _Episode, i: int) -> None:
    """Put sample ``i`` of ``ep`` into ``data`` and compute the derived quantities."""
    data.time = ep.times[i]
    data.qpos[:] = ep.qpos[i]
    data.qvel[:] = 0.0
    if ep.act is not None:
        data.act[:] = ep.act[i]
    mujoco.mj_forward(model, data)


def _name_id(mujoco: ModuleType, model: mujoco.MjModel, kind: str, name: str) -> int:
    """Id of a named camera or site, or :class:`UnknownNameError` listing the valid names."""
    obj = {"camera": mujoco.mjtObj.mjOBJ_CAMERA, "site": mujoco.mjtObj.mjOBJ_SITE}[kind]
    idx = mujoco.mj_name2id(model, obj, name)
    if idx < 0:
        count = model.ncam if kind == "camera" else model.nsite
        valid = [mujoco.mj_id2name(model, obj, i) or f"#{i}" for i in range(count)]
        raise UnknownNameError(kind, name, valid)
    return int(idx)


def _check_size(width: int, height: int) -> None:
    """Frame dimensions must be even (yuv420p) and not tiny."""
    for key, value in (("width", width), ("height", height)):
        if not isinstance(value, (int, np.integer)) or value < 16 or value % 2:
            raise OutOfRangeError(key, value, "an even integer >= 16 [px]")


def _check_track(
    track: tuple[NDArray[np.float64], NDArray[np.float64]],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Validate a desired track ``(times (R,), points (R, 3))``."""
    t_d = np.asarray(track[0], dtype=np.float64)
    p_d = np.asarray(track[1], dtype=np.float64)
    if t_d.ndim != 1 or len(t_d) == 0 or p_d.shape != (len(t_d), 3):
        raise ConfigError(f"desired_track must be times (R,) and points (R, 3), got {t_d.shape} "
                          f"and {p_d.shape}")
    if not (np.all(np.isfinite(t_d)) and np.all(np.isfinite(p_d))) or np.any(np.diff(t_d) < 0):
        raise ConfigError("desired_track must be finite, its times non-decreasing")
    return t_d, p_d


@dataclass
class _Inset:
    """The error inset of a video: the camera axes, scale, magnification and scale bar."""

    layout: inset_mod.InsetLayout
    font: Any
    right: NDArray[np.float64]  # camera right axis (world, unit)
    up: NDArray[np.float64]  # camera up axis (world, unit)
    ppm: float  # frame scale at the desired path's depth [px/m]
    magnification: float
    bar_m: float  # scale-bar length [m]

    def offsets(self, errors: NDArray[np.float64]) -> NDArray[np.float64]:
        """World errors (K, 3) [m] to offsets from the inset centre (K, 2) [px]."""
        return inset_mod.image_offsets(errors, self.right, self.up, self.magnification * self.ppm)

    def drawer(self, ep: _Episode, i: int, site_pos: NDArray[np.float64]) -> Callable[[Any], None]:
        """The drawing of the inset for sample ``i`` of ``ep`` (site at ``site_pos``)."""
        assert ep.desired is not None and ep.trail is not None and ep.trail_idx is not None
        err = site_pos - ep.desired[i]
        current = self.offsets(err[None, :])[0]
        n = int(np.searchsorted(ep.trail_idx, i, side="right"))
        trail = np.vstack([ep.trail[:n], current[None, :]])

        def draw(img: Any) -> None:
            inset_mod.draw_inset(img, self.layout, self.font, magnification=self.magnification,
                                 bar_m=self.bar_m, ppm=self.ppm, trail=trail, current=current,
                                 error_norm=float(np.linalg.norm(err)), desired_rgba=DESIRED_RGBA,
                                 trace_rgba=TRACE_RGBA)

        return draw


def _prepare_inset(
    mujoco: ModuleType,
    model: mujoco.MjModel,
    data: mujoco.MjData,
    episodes: list[_Episode],
    cam_id: int,
    width: int,
    height: int,
    margin: int,
    clear: int,
    magnification: float | None,
) -> _Inset | None:
    """Camera axes, scale and magnification of the error inset; the episodes' error trails.

    The episodes carry ``desired`` and their trace grid (``trace``, ``trace_idx``, before
    decimation). The camera's axes and position are taken at the first state (the scene
    files' cameras are fixed). The box takes the corner that hides the fewest points of the
    desired and actual paths, the same in every panel. Returns ``None`` when the automatic
    magnification says the error is visible without one
    (:func:`bench.reporting.video_inset.choose_magnification`).
    """
    _set_state(mujoco, model, data, episodes[0], 0)
    xmat = np.asarray(data.cam_xmat[cam_id], dtype=np.float64).reshape(3, 3)
    right, up, back = xmat[:, 0].copy(), xmat[:, 1].copy(), xmat[:, 2]
    pts = np.vstack([ep.desired for ep in episodes if ep.desired is not None])
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    depth = float((centre - data.cam_xpos[cam_id]) @ -back)
    ppm = inset_mod.pixels_per_metre(height, float(model.cam_fovy[cam_id]), depth)
    seen = [pts] + [ep.trace for ep in episodes if ep.trace is not None]
    layout = inset_mod.choose_layout(
        width, height, margin, clear,
        inset_mod.project_points(np.vstack(seen), data.cam_xpos[cam_id], xmat,
                                 float(model.cam_fovy[cam_id]), width, height))
    errors = []
    for ep in episodes:
        assert ep.desired is not None and ep.trace is not None and ep.trace_idx is not None
        errors.append(ep.trace - ep.desired[ep.trace_idx])
    projected = inset_mod.image_offsets(np.vstack(errors), right, up, 1.0)
    mag = magnification
    if mag is None:
        mag = inset_mod.choose_magnification(np.linalg.norm(projected, axis=1), ppm, layout.radius)
        if mag is None:
            for ep in episodes:
                ep.desired = None
            return None
    inset = _Inset(layout, _font(layout.font_px), right, up, ppm, float(mag),
                   inset_mod.choose_bar(float(mag), ppm, layout.max_bar))
    for ep, err in zip(episodes, errors, strict=True):
        assert ep.trace_idx is not None
        off = inset.offsets(err)
        keep = _decimate(np.c_[off, np.zeros(len(off))], 0.5, _MAX_TRAIL_SEGMENTS)
        ep.trail, ep.trail_idx = off[keep], ep.trace_idx[keep]
    return inset


def _render(
    model: mujoco.MjModel,
    episodes: list[_Episode],
    out_path: str | os.PathLike[str],
    *,
    camera: str,
    width: int,
    height: int,
    shadows: bool,
    fps: float | None,
    trace_site: str | None,
    desired_path: NDArray[np.float64] | None,
    line_width: float | None,
    msaa: int | None,
    progress: ProgressCallback | None,
    desired_track: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    error_magnification: float | None = None,
) -> Path:
    """Render ``episodes`` side by side (each ``width`` wide) into one MP4."""
    mujoco = _mujoco()
    _check_size(width, height)
    fps = DEFAULT_FPS if fps is None else float(fps)
    if not fps > 0:
        raise OutOfRangeError("fps", fps, "> 0 [frames/s]")
    if msaa is not None and not 0 <= msaa <= 16:
        raise OutOfRangeError("msaa", msaa, "0..16 samples per pixel")
    out = Path(out_path)
    cam_id = _name_id(mujoco, model, "camera", camera)
    site_id = None if trace_site is None else _name_id(mujoco, model, "site", trace_site)
    data = mujoco.MjData(model)

    desired = None
    if desired_path is not None:
        desired = np.asarray(desired_path, dtype=np.float64)
        if desired.ndim != 2 or desired.shape[1] != 3 or not np.all(np.isfinite(desired)):
            raise ConfigError(f"desired_path must be finite with shape (N, 3), got {desired.shape}")

    if error_magnification is not None and not (np.isfinite(error_magnification)
                                                and error_magnification >= 0):
        raise OutOfRangeError("error_magnification", error_magnification, ">= 0 (0: no inset)")
    if desired_track is not None and site_id is not None and error_magnification != 0:
        t_d, p_d = _check_track(desired_track)
        for ep in episodes:
            ep.desired = p_d[nearest_indices(t_d, ep.times)]

    # Actual-path traces: site positions on a grid of at most _MAX_TRACE_SAMPLES samples.
    if site_id is not None:
        for ep in episodes:
            grid = np.unique(
                np.linspace(0, len(ep.times) - 1, min(len(ep.times), _MAX_TRACE_SAMPLES))
                .round()
                .astype(np.intp)
            )
            pts = np.empty((len(grid), 3))
            for k, i in enumerate(grid):
                data.qpos[:] = ep.qpos[i]
                mujoco.mj_kinematics(model, data)
                pts[k] = data.site_xpos[site_id]
            ep.trace, ep.trace_idx = pts, grid
    overlay = _Overlay(height)
    inset = None
    if any(ep.desired is not None for ep in episodes):
        inset = _prepare_inset(mujoco, model, data, episodes, cam_id, width, height,
                               2 * overlay.pad, overlay.row, error_magnification)
    if desired is not None:
        tol = _SEGMENT_TOL * _extent(desired)
        desired = np.ascontiguousarray(desired[_decimate(desired, tol, _MAX_PATH_SEGMENTS)])
    for ep in episodes:
        if ep.trace is not None and ep.trace_idx is not None:
            keep = _decimate(ep.trace, _SEGMENT_TOL * _extent(ep.trace), _MAX_TRACE_SEGMENTS)
            ep.trace, ep.trace_idx = ep.trace[keep], ep.trace_idx[keep]

    t_frames = frame_times(min(ep.times[0] for ep in episodes), max(ep.times[-1] for ep in episodes), fps)
    indices = [nearest_indices(ep.times, t_frames) for ep in episodes]
    n_frames = len(t_frames)
    lw = max(1.0, 2.5 * height / 480) if line_width is None else float(line_width)
    desired_rgba = np.array(DESIRED_RGBA, dtype=np.float32)
    trace_rgba = np.array(TRACE_RGBA, dtype=np.float32)
    legend = []
    if desired is not None:
        legend.append(("desired", DESIRED_RGBA))
    if site_id is not None:
        legend.append(("actual", TRACE_RGBA))
    n_lines = (0 if desired is None else len(desired)) + max(
        (0 if ep.trace is None else len(ep.trace)) for ep in episodes
    )
    max_geom = 10000 + 2 * model.ngeom + n_lines

    # The off-screen buffer must hold the frame, and its multisampling is fixed when the
    # renderer's context is made: change both for that moment only.
    vis, quality = model.vis.global_, model.vis.quality
    saved = (vis.offwidth, vis.offheight, quality.offsamples)
    try:
        vis.offwidth, vis.offheight = max(saved[0], width), max(saved[1], height)
        if msaa is not None:
            quality.offsamples = int(msaa)
        renderer = mujoco.Renderer(model, height, width, max_geom=max_geom)
    except Exception as exc:
        raise _egl_error(exc) from exc
    finally:
        vis.offwidth, vis.offheight, quality.offsamples = saved

    frame = np.empty((height, width * len(episodes), 3), dtype=np.uint8)
    with renderer, _Mp4Writer(out, frame.shape[1], height, fps) as writer:
        scene = renderer.scene
        for f in range(n_frames):
            for e, ep in enumerate(episodes):
                i = int(indices[e][f])
                _set_state(mujoco, model, data, ep, i)
                renderer.update_scene(data, camera=cam_id)
                scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = bool(shadows)
                if desired is not None:
                    _add_polyline(mujoco, scene, desired, desired_rgba, 2.0 * lw)
                if site_id is not None and ep.trace is not None and ep.trace_idx is not None:
                    n = int(np.searchsorted(ep.trace_idx, i, side="right"))
                    trace = np.vstack([ep.trace[:n], data.site_xpos[site_id][None, :]])
                    # Pulled 0.3 % towards the camera, the trace wins the depth test where it
                    # lies on the (wider) desired path: a green rim around a good trace.
                    trace += _TRACE_LIFT * (data.cam_xpos[cam_id] - trace)
                    _add_polyline(mujoco, scene, trace, trace_rgba, lw)
                img = renderer.render()
                extra = None
                if inset is not None and site_id is not None:
                    extra = inset.drawer(ep, i, data.site_xpos[site_id])
                frame[:, e * width : (e + 1) * width] = overlay.apply(
                    img, ep.label, float(ep.times[i]), legend, extra
                )
                if e > 0:  # a thin dark separator between the halves
                    frame[:, e * width - 1 : e * width + 1] = 32
            writer.write(frame)
            if progress is not None:
                progress(f + 1, n_frames)
    return out


def render_episode(
    model: mujoco.MjModel,
    qpos: NDArray[np.float64],
    times: NDArray[np.float64],
    out_path: str | os.PathLike[str],
    *,
    camera: str,
    width: int = 640,
    height: int = 480,
    shadows: bool = False,
    fps: float | None = None,
    trace_site: str | None = "ee",
    desired_path: NDArray[np.float64] | None = None,
    label: str = "",
    act: NDArray[np.float64] | None = None,
    line_width: float | None = None,
    msaa: int | None = None,
    progress: ProgressCallback | None = None,
    desired_track: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    error_magnification: float | None = None,
) -> Path:
    """Render one recorded episode to an MP4 (H.264, yuv420p) through EGL.

    Each frame shows the state nearest in time to the frame time, seen from a fixed camera of
    the scene file, with the desired path (green), the actual path of ``trace_site`` so far
    (orange), the label top-left, ``t = … s`` top-right and, with ``desired_track``, the
    magnified error inset bottom-right. States after the first non-finite
    one (a diverged run) are not shown: the video holds the last finite state.

    Args:
        model: The scene's model. Its off-screen buffer size is enlarged temporarily if needed.
        qpos: Joint positions per sample [rad or m], shape (T, nq).
        times: Sample times, non-decreasing [s], shape (T,); may be at control rate.
        out_path: Output file (``.mp4``); written to a temporary file in the same directory
            and moved into place atomically. Parent directories are created.
        camera: Name of a camera defined in the scene file.
        width: Frame width [px], even.
        height: Frame height [px], even.
        shadows: Render shadows (several times slower on a CPU).
        fps: Video frame rate [frames/s]; ``None`` means :data:`DEFAULT_FPS` (30). The video
            plays in real time.
        trace_site: Site whose path is drawn as a trace; ``None`` draws no trace.
        desired_path: Desired path in world coordinates [m], shape (N, 3), or ``None``.
        label: Text shown top-left (the controller's name).
        act: Actuator activations per sample, shape (T, na), or ``None``.
        line_width: Width of the path lines [px]; ``None`` scales 2.5 px with ``height / 480``.
        msaa: Multisample anti-aliasing samples per pixel; ``None`` keeps the scene file's
            ``<visual><quality offsamples>`` (MuJoCo's default 4). 0 is ~4x faster on a CPU.
        progress: Called as ``progress(frames_done, frames_total)`` after every frame.
        desired_track: The desired position of ``trace_site`` over time, ``(times (R,) [s],
            points (R, 3) [m])``, looked up at each sample's nearest time (give the episode's
            own sample times for an exact error). With it each panel gets the magnified error
            inset (:mod:`bench.reporting.video_inset`); ``None``: no inset.
        error_magnification: The inset's magnification [-]; ``None`` chooses one of the 1-2-5
            series that keeps 98 % of the errors of all panels in the box (no inset when
            that is below 2: the error is visible in the scene); 0: no inset.

    Returns:
        The path of the written MP4.

    Raises:
        RenderError: EGL is unavailable or ``mujoco`` uses another OpenGL backend.
        UnknownNameError: ``camera`` or ``trace_site`` is not in the model.
        ConfigError: Array shapes, frame size or frame rate are invalid.
    """
    ep = _episode(model, qpos, times, act, label, "episode")
    return _render(
        model,
        [ep],
        out_path,
        camera=camera,
        width=width,
        height=height,
        shadows=shadows,
        fps=fps,
        trace_site=trace_site,
        desired_path=desired_path,
        line_width=line_width,
        msaa=msaa,
        progress=progress,
        desired_track=desired_track,
        error_magnification=error_magnification,
    )


def render_side_by_side(
    model: mujoco.MjModel,
    qpos_left: NDArray[np.float64],
    qpos_right: NDArray[np.float64],
    times: NDArray[np.float64],
    out_path: str | os.PathLike[str],
    *,
    camera: str,
    labels: tuple[str, str] = ("", ""),
    times_right: NDArray[np.float64] | None = None,
    act_left: NDArray[np.float64] | None = None,
    act_right: NDArray[np.float64] | None = None,
    width: int = 640,
    height: int = 480,
    shadows: bool = False,
    fps: float | None = None,
    trace_site: str | None = "ee",
    desired_path: NDArray[np.float64] | None = None,
    line_width: float | None = None,
    msaa: int | None = None,
    progress: ProgressCallback | None = None,
    desired_track: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    error_magnification: float | None = None,
) -> Path:
    """Render two episodes of the same scenario side by side into one MP4 of width 2 * width.

    Both halves are drawn as in :func:`render_episode` (same camera, desired path, trace
    colours, the error inset at the same magnification) and labelled with their controller's
    name. ``desired_track`` serves both episodes. The video spans both episodes; a
    shorter one holds its last state.

    Args:
        model: The scene's model.
        qpos_left: Joint positions of the left episode [rad or m], shape (T, nq).
        qpos_right: Joint positions of the right episode [rad or m], shape (T2, nq).
        times: Sample times of the left episode (and of the right one unless
            ``times_right`` is given) [s], shape (T,).
        out_path: Output file (``.mp4``), written atomically.
        camera: Name of a camera defined in the scene file.
        labels: Texts shown top-left in the left and right half (controller names).
        times_right: Sample times of the right episode [s], shape (T2,), or ``None``.
        act_left: Actuator activations of the left episode, shape (T, na), or ``None``.
        act_right: Actuator activations of the right episode, shape (T2, na), or ``None``.
        width: Width of each half [px], even.
        height: Frame height [px], even.
        shadows: Render shadows.
        fps: Video frame rate [frames/s]; ``None`` means :data:`DEFAULT_FPS`.
        trace_site: Site whose path is drawn as a trace; ``None`` draws no trace.
        desired_path: Desired path in world coordinates [m], shape (N, 3), or ``None``.
        line_width: Width of the path lines [px]; ``None`` scales with ``height``.
        msaa: Multisample anti-aliasing samples per pixel; ``None`` keeps the scene's setting.
        progress: Called as ``progress(frames_done, frames_total)`` after every frame.
        desired_track: As in :func:`render_episode`; it serves both episodes.
        error_magnification: As in :func:`render_episode`, one for both halves.

    Returns:
        The path of the written MP4.

    Raises:
        RenderError: EGL is unavailable or ``mujoco`` uses another OpenGL backend.
        UnknownNameError: ``camera`` or ``trace_site`` is not in the model.
        ConfigError: Array shapes, frame size or frame rate are invalid.
    """
    t_right = times if times_right is None else times_right
    left = _episode(model, qpos_left, times, act_left, labels[0], "left episode")
    right = _episode(model, qpos_right, t_right, act_right, labels[1], "right episode")
    return _render(
        model,
        [left, right],
        out_path,
        camera=camera,
        width=width,
        height=height,
        shadows=shadows,
        fps=fps,
        trace_site=trace_site,
        desired_path=desired_path,
        line_width=line_width,
        msaa=msaa,
        progress=progress,
        desired_track=desired_track,
        error_magnification=error_magnification,
    )
