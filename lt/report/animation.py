"""A robot following its task, as a 3-D line drawing from the stored pose timeseries.

``robot_lines(robot, x)`` gives the segments to draw for one pose: base joints, legs
(3-SPS-1S: A_i to B_i and the central leg to P) or sliders and rods (6-PUS: rails,
U_i to S_i from ``rod_points``), the platform outline and the beam (0.25 m along the
platform's beam axis). ``animate`` turns them into an animated GIF
(``matplotlib.animation.PillowWriter``) and a strip of frames for the PDF.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter

from lt.report.figures import new_figure

__all__ = ["animate", "pose_samples", "robot_lines"]

_BEAM_LENGTH = 0.25  # m: long enough to see where it points, short enough to keep the scale


def robot_lines(robot, x: np.ndarray, beam_axis=(1.0, 0.0, 0.0)) -> list[tuple[np.ndarray, str]]:
    """Segments of one pose: a list of (points of shape (k, 3) in m, colour) (``robot.drawing``)."""
    return robot.drawing(np.asarray(x, float), beam_axis, _BEAM_LENGTH)


def pose_samples(ts, pose_names, frames: int) -> tuple[np.ndarray, np.ndarray]:
    """About ``frames`` evenly spaced (t, pose) samples among the finite ones."""
    cols = [f"x_{n}" for n in pose_names]
    x = ts[cols].to_numpy(float)
    t = ts["t"].to_numpy(float)
    ok = np.flatnonzero(np.all(np.isfinite(x), axis=1))
    if ok.size == 0:
        return t[:0], x[:0]
    idx = ok[np.unique(np.linspace(0, ok.size - 1, frames).round().astype(int))]
    return t[idx], x[idx]


def _limits(robot, poses, beam_axis):
    pts = np.vstack([np.vstack([p for p, _ in robot_lines(robot, x, beam_axis)]) for x in poses[:: max(len(poses) // 10, 1)]])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = (lo + hi) / 2, max((hi - lo).max() / 2, 0.05)
    return mid - half, mid + half


def _draw(ax, robot, x, lim, beam_axis, label):
    ax.cla()
    for pts, color in robot_lines(robot, x, beam_axis):
        ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color=color, lw=1.6)
    ax.set_xlim(lim[0][0], lim[1][0])
    ax.set_ylim(lim[0][1], lim[1][1])
    ax.set_zlim(lim[0][2], lim[1][2])
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)", fontsize=7)
    ax.set_ylabel("y (m)", fontsize=7)
    ax.set_zlabel("z (m)", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.set_title(label, fontsize=8)


def animate(robot, ts, pose_names, title: str, frames: int = 40, fps: int = 8, beam_axis=(1.0, 0.0, 0.0),
            strip_frames: int = 6):
    """An animated GIF (bytes) of the robot's stored poses and a Figure with a frame strip.

    Returns None, None when the timeseries holds no finite pose.
    """
    t, poses = pose_samples(ts, pose_names, frames)
    if len(t) == 0:
        return None, None
    lim = _limits(robot, poses, beam_axis)
    fig = new_figure(4.2, 4.2)
    ax = fig.add_subplot(projection="3d")

    def update(k):
        _draw(ax, robot, poses[k], lim, beam_axis, f"{title}\nt = {t[k]:.2f} s")
        return []

    anim = FuncAnimation(fig, update, frames=len(t), blit=False)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "anim.gif"
        anim.save(str(path), writer=PillowWriter(fps=fps), dpi=70)
        gif = path.read_bytes()
    strip = new_figure(11, 2.6, title)
    picks = np.unique(np.linspace(0, len(t) - 1, strip_frames).round().astype(int))
    for j, k in enumerate(picks):
        sx = strip.add_subplot(1, len(picks), j + 1, projection="3d")
        _draw(sx, robot, poses[k], lim, beam_axis, f"t = {t[k]:.2f} s")
    return gif, strip
