"""The tracker at work: robot, welding arm, SMR and beam, with the miss made visible.

Each frame (800 x 560 px) has three panels, drawn with Pillow from the stored run:

- the scene, in the arm's base frame (m): the welding arm (base yaw, shoulder, elbow)
  carrying the SMR, the tracker at ``task.tracker_origin`` with the beam it sends
  (red) and the beam its reference asks for (grey, dashed), each drawn to the SMR's
  range;
- the robot close up: legs or rods, the platform and its beam axis;
- the miss: the plane through the target at ``metrics.beam_range_m`` along the
  reference beam, seen along that beam, in mm: the target at the centre, where the
  actual beam crosses the plane (with its recent trail) and the miss distance; below,
  the miss against time with a cursor.

The SMR moves with the arm's simulated trajectory (``lt.tasks.arm_sim.smr_trajectory``,
the same cached simulation the tracking task was built from). The task's reference
aims only phi at the SMR (psi follows the paper's ramp), so the reference beam does not
end on the SMR; the miss the metrics report is against the reference beam's target,
and that is what the third panel shows. ``animate`` returns the GIF bytes, writes the
GIF (and an MP4 where ffmpeg is on PATH) and a still of four frames for the PDF.
"""

from __future__ import annotations

import io
import math
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from lt.report.document import AxesLabels, Plot

__all__ = ["FRAME_SIZE", "animate", "robot_lines", "scene_of"]

FRAME_SIZE = (800, 560)   # px: readable at 800 px wide
_SS = 2                   # supersampling for smooth lines
_BEAM_LENGTH = 0.25       # m, the beam axis drawn on the close-up
_TRAIL = 12               # frames of the beam's trail in the miss panel
_RGB = {"0.5": (128, 128, 128), "0.6": (153, 153, 153), "C0": (31, 119, 180), "C1": (255, 127, 14),
        "C2": (44, 160, 44), "C3": (214, 39, 40), "k": (20, 20, 20)}
_DEFAULT_ORIGIN = (2.19, -0.141, 0.8)


def robot_lines(robot, x: np.ndarray, beam_axis=(1.0, 0.0, 0.0)) -> list[tuple[np.ndarray, str]]:
    """Segments of one pose: a list of (points of shape (k, 3) in m, colour) (``robot.drawing``)."""
    return robot.drawing(np.asarray(x, float), beam_axis, _BEAM_LENGTH)


@dataclass(frozen=True)
class Scene:
    """What the frames show, sampled at the frame times (arrays of length n).

    t (s); pose, ref (n, dof); origin (n, 3): beam origin in the arm frame (m);
    beam, ref_beam (n, 3): unit directions; smr (n, 3) m; shoulder (n, 3), elbow (n, 3) m;
    target (n, 3): the reference beam at the beam range (m); miss_mm (n,); hit (n, 2):
    where the beam crosses the target plane, mm in the plane's (u, v) axes; t_all,
    miss_all: the miss at every stored sample (s, mm).
    """

    t: np.ndarray
    pose: np.ndarray
    origin: np.ndarray
    beam: np.ndarray
    ref_beam: np.ndarray
    smr: np.ndarray
    shoulder: np.ndarray
    elbow: np.ndarray
    target: np.ndarray
    miss_mm: np.ndarray
    hit: np.ndarray
    t_all: np.ndarray
    miss_all: np.ndarray
    beam_range: float


def scene_of(cfg: dict, ts, pose_names, frames: int = 90) -> Scene | None:
    """The scene of a stored run (its resolved config and timeseries); None without poses."""
    from lt.tasks import pointing
    from lt.tasks.arm_sim import smr_trajectory
    from lt.tasks.disturbance import disturbance_from_config
    from lt.tasks.serial_arm import arm_from_config

    names = list(pose_names)
    ang = [f"x_{n}" for n in ("omega", "phi", "psi")]
    if ts.empty or not all(c in ts for c in ang):
        return None
    x_all = ts[[f"x_{n}" for n in names]].to_numpy(float)
    r_all = ts[[f"ref_{n}" for n in names]].to_numpy(float)
    t_all = ts["t"].to_numpy(float)
    ok = np.flatnonzero(np.all(np.isfinite(x_all), axis=1))
    if ok.size == 0:
        return None
    task = cfg.get("task") or {}
    axis = np.asarray(task.get("beam_axis", pointing.E_X), float)
    origin0 = np.asarray(task.get("tracker_origin", _DEFAULT_ORIGIN), float)
    beam_range = float((cfg.get("metrics") or {}).get("beam_range_m", 1.0))
    home = np.asarray((cfg.get("robot") or {}).get("home_pose", np.zeros(len(names))), float)
    pos_idx = [names.index(n) for n in ("x", "y", "z") if n in names]
    ang_idx = [names.index(n) for n in ("omega", "phi", "psi")]

    def origin_of(x):
        if pos_idx:
            return origin0 + x[:, pos_idx] - home[pos_idx]
        return np.broadcast_to(origin0, (len(x), 3)).copy()

    beam_all = pointing.beam_direction(x_all[:, ang_idx], axis)
    ref_all = pointing.beam_direction(r_all[:, ang_idx], axis)
    o_all, o_ref = origin_of(x_all), origin_of(r_all)
    target_all = o_ref + beam_range * ref_all
    miss_all = np.full(len(t_all), np.nan)
    miss_all[ok] = 1e3 * pointing.miss_distance(x_all[ok][:, ang_idx], o_all[ok], target_all[ok], axis)

    idx = ok[np.unique(np.linspace(0, ok.size - 1, frames).round().astype(int))]
    t = t_all[idx]
    try:
        arm_cfg = arm_from_config(cfg.get("arm"))
        dist_cfg = cfg.get("disturbance") or {"kind": "none"}
        dist = disturbance_from_config(dist_cfg) if str(dist_cfg.get("kind", "none")) != "none" else None
        duration = float(task.get("duration", t_all[-1]))  # the task's own duration: the cached arm run
        traj = smr_trajectory(arm_cfg, duration, disturbance=dist)
        k = np.clip(np.searchsorted(traj.t, t), 0, len(traj.t) - 1)
        smr = traj.position[k]
        yaw, q = traj.yaw[k], traj.q[k]
        l1, _ = arm_cfg.link_lengths
        h = arm_cfg.shoulder_height
        shoulder = np.stack([np.zeros_like(yaw), np.zeros_like(yaw), np.full_like(yaw, h)], -1)
        elbow = np.stack([l1 * np.cos(q[:, 0]) * np.cos(yaw), l1 * np.cos(q[:, 0]) * np.sin(yaw),
                          h + l1 * np.sin(q[:, 0])], -1)
    except (ValueError, KeyError, TypeError):
        smr = shoulder = elbow = np.full((len(t), 3), np.nan)

    # The target plane's axes: u horizontal and normal to the reference beam, v = beam x u.
    target = target_all[idx]
    rb = ref_all[idx]
    u = np.cross(np.array([0.0, 0.0, 1.0]), rb)
    u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12)
    v = np.cross(rb, u)
    b = beam_all[idx]
    o = o_all[idx]
    s = np.sum((target - o) * rb, 1) / np.maximum(np.sum(b * rb, 1), 1e-9)
    cross = o + s[:, None] * b - target
    hit = 1e3 * np.stack([np.sum(cross * u, 1), np.sum(cross * v, 1)], -1)
    return Scene(t, x_all[idx], o, b, rb, smr, shoulder, elbow, target, miss_all[idx], hit, t_all, miss_all,
                 beam_range)


class _Projector:
    """Orthographic view (azimuth, elevation in degrees) fitted into a pixel box."""

    def __init__(self, points: np.ndarray, box, azim=-55.0, elev=22.0):
        a, e = math.radians(azim), math.radians(elev)
        self.right = np.array([-math.sin(a), math.cos(a), 0.0])
        self.up = np.array([-math.cos(a) * math.sin(e), -math.sin(a) * math.sin(e), math.cos(e)])
        pts = points[np.all(np.isfinite(points), axis=1)]
        uv = np.stack([pts @ self.right, pts @ self.up], -1) if len(pts) else np.zeros((1, 2))
        lo, hi = uv.min(0), uv.max(0)
        x0, y0, x1, y1 = box
        span = np.maximum(hi - lo, 1e-6)
        self.scale = 0.9 * min((x1 - x0) / span[0], (y1 - y0) / span[1])
        self.centre = (lo + hi) / 2
        self.box_centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])

    def __call__(self, p) -> list[tuple[float, float]]:
        p = np.atleast_2d(np.asarray(p, float))
        uv = np.stack([p @ self.right, p @ self.up], -1) - self.centre
        xy = self.box_centre + self.scale * uv * np.array([1.0, -1.0])
        return [(float(a), float(b)) for a, b in xy]


def _font(size: int):
    from matplotlib import font_manager

    try:
        return ImageFont.truetype(font_manager.findfont("DejaVu Sans"), size * _SS)
    except OSError:
        return ImageFont.load_default()


def _dashed(draw, p0, p1, fill, width, dash=10.0):
    (x0, y0), (x1, y1) = p0, p1
    n = max(int(math.hypot(x1 - x0, y1 - y0) / (dash * _SS)), 1)
    for k in range(0, n, 2):
        a, b = k / n, min((k + 1) / n, 1.0)
        draw.line([(x0 + a * (x1 - x0), y0 + a * (y1 - y0)), (x0 + b * (x1 - x0), y0 + b * (y1 - y0))], fill=fill,
                  width=width)


def _nice(value: float) -> float:
    """The smallest of 1, 2, 5 x 10^k at least ``value`` (a readable axis limit)."""
    k = math.floor(math.log10(value))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10.0**k >= value:
            return m * 10.0**k
    return 10.0 ** (k + 1)


def _frames(robot, scene: Scene, title: str, beam_axis) -> list[Image.Image]:
    W, H = FRAME_SIZE[0] * _SS, FRAME_SIZE[1] * _SS
    f_big, f_small, f_title = _font(13), _font(11), _font(14)
    scene_box = (10 * _SS, 40 * _SS, 470 * _SS, 540 * _SS)
    robot_box = (490 * _SS, 40 * _SS, 790 * _SS, 250 * _SS)
    miss_box = (560 * _SS, 280 * _SS, 760 * _SS, 440 * _SS)
    trace_box = (540 * _SS, 475 * _SS, 785 * _SS, 535 * _SS)
    dist = np.linalg.norm(scene.smr - scene.origin, axis=1)
    reach = np.where(np.isfinite(dist), dist, 2.0)
    ends = scene.origin + reach[:, None] * scene.beam
    ref_ends = scene.origin + reach[:, None] * scene.ref_beam
    pts = np.vstack([scene.smr, scene.shoulder, scene.elbow, scene.origin, ends, ref_ends, [[0, 0, 0]]])
    proj = _Projector(pts, scene_box)
    rpts = np.vstack([np.vstack([p for p, _ in robot_lines(robot, x, beam_axis)]) for x in scene.pose[:: max(len(scene.pose) // 8, 1)]])
    rproj = _Projector(rpts, robot_box)
    lim = _nice(1.15 * max(float(np.nanmax(np.abs(scene.hit))) if np.isfinite(scene.hit).any() else 1.0, 1e-3))
    tmax = float(scene.t_all[-1]) if len(scene.t_all) else 1.0
    mfin = scene.miss_all[np.isfinite(scene.miss_all)]
    mmax = float(mfin.max()) if mfin.size else 1.0
    bg = Image.new("RGB", (W, H), "white")
    d = ImageDraw.Draw(bg)
    # --- what every frame shares: panel titles, axes, legends and the whole miss trace
    d.text((scene_box[0], scene_box[1] - 16 * _SS), "scene (arm base frame, m)", fill=(60, 60, 60), font=f_small)
    axes_o = np.array([0.0, 0.0, 0.0])
    for vec, lab in ((np.array([0.5, 0, 0]), "x"), (np.array([0, 0.5, 0]), "y"), (np.array([0, 0, 0.5]), "z")):
        a, b = proj([axes_o, axes_o + vec])
        d.line([a, b], fill=(150, 150, 150), width=2 * _SS)
        d.text((b[0] + 3 * _SS, b[1] - 8 * _SS), f"{lab} (0.5 m)", fill=(120, 120, 120), font=f_small)
    d.text((scene_box[0], scene_box[3] - 30 * _SS), "red: beam sent;  grey dashed: reference beam;  "
           f"+: target at {scene.beam_range:g} m", fill=(80, 80, 80), font=f_small)
    d.text((robot_box[0], robot_box[1] - 16 * _SS), "robot close-up", fill=(60, 60, 60), font=f_small)
    x0, y0, x1, y1 = miss_box
    d.rectangle(miss_box, outline=(120, 120, 120), width=_SS)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    half = (x1 - x0) / 2
    d.line([(cx - half, cy), (cx + half, cy)], fill=(225, 225, 225), width=_SS)
    d.line([(cx, cy - half), (cx, cy + half)], fill=(225, 225, 225), width=_SS)
    d.line([(cx - 8 * _SS, cy), (cx + 8 * _SS, cy)], fill=(20, 20, 20), width=2 * _SS)
    d.line([(cx, cy - 8 * _SS), (cx, cy + 8 * _SS)], fill=(20, 20, 20), width=2 * _SS)
    d.text((x0, y0 - 17 * _SS), "seen along the reference beam", fill=(80, 80, 80), font=f_small)
    d.text((x0 - 6 * _SS, y1 + 3 * _SS), f"-{lim:g}", fill=(80, 80, 80), font=f_small)
    d.text((x1 - 18 * _SS, y1 + 3 * _SS), f"+{lim:g}", fill=(80, 80, 80), font=f_small)
    d.text((cx - 45 * _SS, y1 + 3 * _SS), "horizontal (mm)", fill=(80, 80, 80), font=f_small)
    d.text((x0 - 55 * _SS, cy - 8 * _SS), "vertical\n(mm)", fill=(80, 80, 80), font=f_small)
    a0, b0, a1, b1 = trace_box
    d.rectangle(trace_box, outline=(160, 160, 160), width=_SS)
    fin = np.isfinite(scene.miss_all)
    if fin.any():
        tt = scene.t_all[fin][:: max(1, fin.sum() // 600)]
        mm = scene.miss_all[fin][:: max(1, fin.sum() // 600)]
        d.line([(a0 + (a1 - a0) * ti / tmax, b1 - (b1 - b0) * mi / mmax) for ti, mi in zip(tt, mm)],
               fill=(214, 39, 40), width=_SS)
    d.text((a0, b0 - 16 * _SS), f"miss (mm, 0 to {mmax:.3g}) against t (s, 0 to {tmax:g})", fill=(80, 80, 80),
           font=f_small)

    def to_px(h):
        return cx + h[0] / lim * half, cy - h[1] / lim * half

    out = []
    for k in range(len(scene.t)):
        im = bg.copy()
        d = ImageDraw.Draw(im)
        d.text((10 * _SS, 8 * _SS), f"{title}    t = {scene.t[k]:5.2f} s", fill=(20, 20, 20), font=f_title)
        # --- scene
        if np.isfinite(scene.smr[k]).all():
            base = np.array([0.0, 0.0, 0.0])
            d.line(proj([base, scene.shoulder[k]]), fill=(90, 90, 90), width=7 * _SS)
            d.line(proj([scene.shoulder[k], scene.elbow[k], scene.smr[k]]), fill=(44, 160, 44), width=6 * _SS)
            (sx, sy), = proj(scene.smr[k])
            r = 7 * _SS
            d.ellipse([sx - r, sy - r, sx + r, sy + r], outline=(20, 20, 20), fill=(250, 210, 60), width=2 * _SS)
            d.text((sx + 10 * _SS, sy - 6 * _SS), "SMR", fill=(20, 20, 20), font=f_big)
            (ex, ey), = proj(scene.elbow[k])
            d.text((ex + 8 * _SS, ey - 16 * _SS), "welding arm", fill=(44, 120, 44), font=f_small)
        o = scene.origin[k]
        _dashed(d, *proj([o, ref_ends[k]]), fill=(140, 140, 140), width=2 * _SS)
        d.line(proj([o, ends[k]]), fill=(214, 39, 40), width=3 * _SS)
        (tx, ty), = proj(scene.target[k])
        d.line([(tx - 6 * _SS, ty), (tx + 6 * _SS, ty)], fill=(20, 20, 20), width=2 * _SS)
        d.line([(tx, ty - 6 * _SS), (tx, ty + 6 * _SS)], fill=(20, 20, 20), width=2 * _SS)
        (ox, oy), = proj(o)
        d.rectangle([ox - 9 * _SS, oy - 9 * _SS, ox + 9 * _SS, oy + 9 * _SS], outline=(31, 119, 180), width=3 * _SS)
        d.text((ox - 40 * _SS, oy + 12 * _SS), "tracker (robot)", fill=(31, 119, 180), font=f_small)
        # --- robot close-up
        for p, color in robot_lines(robot, scene.pose[k], beam_axis):
            d.line(rproj(p), fill=_RGB.get(color, (0, 0, 0)), width=3 * _SS)
        # --- miss panel
        trail = [to_px(h) for h in scene.hit[max(0, k - _TRAIL): k + 1] if np.isfinite(h).all()]
        if len(trail) > 1:
            d.line(trail, fill=(240, 160, 160), width=2 * _SS)
        if np.isfinite(scene.hit[k]).all():
            hx, hy = to_px(np.clip(scene.hit[k], -lim, lim))
            r = 5 * _SS
            d.ellipse([hx - r, hy - r, hx + r, hy + r], fill=(214, 39, 40))
        d.text((x0, y0 - 34 * _SS), f"miss at the target: {scene.miss_mm[k]:.3g} mm", fill=(214, 39, 40), font=f_big)
        # --- the cursor on the miss against time
        cur = a0 + (a1 - a0) * scene.t[k] / tmax
        d.line([(cur, b0), (cur, b1)], fill=(20, 20, 20), width=_SS)
        out.append(im.reduce(_SS))  # the supersampled frame averaged down to FRAME_SIZE
    return out


def _still(frames: list[Image.Image], name: str, caption: str) -> Plot:
    picks = [frames[i] for i in np.unique(np.linspace(0, len(frames) - 1, 4).round().astype(int))]
    w, h = FRAME_SIZE
    sheet = Image.new("RGB", (2 * w, h * ((len(picks) + 1) // 2)), "white")
    for i, im in enumerate(picks):
        sheet.paste(im, ((i % 2) * w, (i // 2) * h))
    buf = io.BytesIO()
    sheet.save(buf, format="PNG", optimize=False)
    dpi = 160.0
    labels = (AxesLabels("scene", "x (m)", "y (m)", "z (m)"),
              AxesLabels("miss at the target", "horizontal (mm)", "vertical (mm)"),
              AxesLabels("miss against time", "t (s)", "miss (mm)"))
    return Plot(buf.getvalue(), (sheet.width / dpi, sheet.height / dpi), caption, name, labels, dpi)


def animate(robot, cfg: dict, ts, pose_names, title: str, out_stem: Path | None = None, frames: int = 90,
            fps: int = 10, beam_axis=None):
    """The animation of one run.

    Returns
    -------
    gif : bytes or None
        None when the timeseries holds no finite pose.
    still : Plot or None
        Four frames on one sheet, for the PDF.
    files : tuple of Path
        ``<out_stem>.gif`` and, where ffmpeg exists, ``<out_stem>.mp4`` (empty without ``out_stem``).
    """
    scene = scene_of(cfg, ts, pose_names, frames)
    if scene is None:
        return None, None, ()
    axis = beam_axis if beam_axis is not None else (cfg.get("task") or {}).get("beam_axis", (1.0, 0.0, 0.0))
    images = _frames(robot, scene, title, axis)
    palette = images[len(images) // 2].quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    quant = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    buf = io.BytesIO()
    quant[0].save(buf, format="GIF", save_all=True, append_images=quant[1:], duration=int(1000 / fps), loop=0)
    gif = buf.getvalue()
    files = []
    if out_stem is not None:
        from lt.io import atomic_open

        out_stem = Path(out_stem)
        with atomic_open(out_stem.with_suffix(".gif")) as fh:
            fh.write(gif)
        files.append(out_stem.with_suffix(".gif"))
        mp4 = _mp4(images, out_stem.with_suffix(".mp4"), fps)
        if mp4 is not None:
            files.append(mp4)
    still = _still(images, f"anim-still-{title}", title)
    return gif, still, tuple(files)


def _mp4(images: list[Image.Image], path: Path, fps: int) -> Path | None:
    """Encode the frames with ffmpeg (H.264, yuv420p); None when ffmpeg is absent or fails."""
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        return None
    w, h = FRAME_SIZE
    tmp = path.with_name(f".{path.name}.tmp.mp4")
    # Frame by frame into the pipe: subprocess.run(input=...) would write it 4 KiB at a time.
    proc = subprocess.Popen([ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s",
                             f"{w}x{h}", "-r", str(fps), "-i", "-", "-pix_fmt", "yuv420p", "-vcodec", "libx264",
                             "-preset", "veryfast", str(tmp)],
                            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for im in images:
            proc.stdin.write(im.tobytes())
    except BrokenPipeError:
        pass
    finally:
        proc.stdin.close()
    if proc.wait() != 0 or not tmp.is_file():
        tmp.unlink(missing_ok=True)
        return None
    tmp.replace(path)
    return path
