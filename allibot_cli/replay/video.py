"""Videos of a run: the simulator's overhead view (sim runs) or an animated floor plot
(recorded runs); ``.mp4`` through OpenCV's ``VideoWriter``, ``.gif`` through Pillow.

:class:`SimFilm` wraps a :class:`~allibot_cli.backends.sim.plant.SimPlant` as a plant of its own:
the episode loop drives it as usual, and after each control tick it renders the overhead view
once a frame is due. Rendering (PyBullet's TinyRenderer in DIRECT mode) reads the world, never
steps it, so the filmed replay is the same simulation as the unfilmed one.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from allibot_cli.core.plant import Observation, Plant
from allibot_cli.errors import UsageError

CAMERA_FOV_DEG = 60.0
# Margin around the course in the view (m), so the robot's start and goal circle both show.
VIEW_MARGIN_M = 0.45
# Colours of the film only (visual shapes; the physics never reads them): a dark robot on a
# light floor, with the front marker red and the rear marker green as on the real robot.
FLOOR_RGBA = (0.85, 0.85, 0.82, 1.0)
ROBOT_RGBA = (0.25, 0.35, 0.25, 1.0)
FRONT_RGBA = (0.85, 0.1, 0.1, 1.0)
REAR_RGBA = (0.1, 0.7, 0.2, 1.0)


def write_frames(frames: list[np.ndarray], path: Path, fps: float) -> Path:
    """RGB frames (h, w, 3) uint8 to ``path`` (.mp4 or .gif)."""
    if not frames:
        raise UsageError(f"--video {path}: the run has no samples to film")
    suffix = path.suffix.lower()
    if suffix == ".gif":
        from PIL import Image

        # Pillow's default per-frame median-cut palette is slow; the fast octree is plenty for
        # plots and flat-shaded renders.
        images = [
            Image.fromarray(f).quantize(colors=128, method=Image.Quantize.FASTOCTREE)
            for f in frames
        ]
        images[0].save(
            path,
            save_all=True,
            append_images=images[1:],
            duration=round(1000.0 / fps),
            loop=0,
            optimize=False,
        )
        return path
    import cv2

    h, w = frames[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
    if not writer.isOpened():
        raise UsageError(f"--video {path}: OpenCV cannot write an mp4 here; try FILE.gif")
    try:
        for f in frames:
            writer.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    finally:
        writer.release()
    return path


class SimFilm(Plant):
    """A simulated plant that films itself from above; see the module docstring."""

    def __init__(self, plant: Any, terrain: Any, fps: float, size: tuple[int, int]):
        self.plant = plant
        self.joint_map = plant.joint_map
        self.fps = fps
        self.width, self.height = size
        self.frames: list[np.ndarray] = []
        self._next_frame_s = 0.0
        self._path: list[tuple[float, float]] = []
        self._course = terrain.course
        self._camera()

    def _camera(self) -> None:
        # Private handles of SimPlant: the physics client renders the view (it has no public
        # render call yet).
        p, cid = self.plant._p, self.plant._cid
        (x0, y0), (x1, y1) = self._course.start_xy_m, self._course.goal_xy_m
        cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        half_w = 0.5 * abs(x1 - x0) + VIEW_MARGIN_M
        half_h = 0.5 * abs(y1 - y0) + VIEW_MARGIN_M
        aspect = self.width / self.height
        tan_half = math.tan(math.radians(CAMERA_FOV_DEG / 2))
        height = max(half_h / tan_half, half_w / (tan_half * aspect))
        # Looking straight down with +y up in the image puts +x to the right.
        self._view = p.computeViewMatrix(
            cameraEyePosition=[cx, cy, height],
            cameraTargetPosition=[cx, cy, 0.0],
            cameraUpVector=[0.0, 1.0, 0.0],
            physicsClientId=cid,
        )
        self._projection = p.computeProjectionMatrixFOV(
            CAMERA_FOV_DEG, aspect, 0.05, height + 2.0, physicsClientId=cid
        )
        self._vp = (
            np.asarray(self._projection).reshape(4, 4).T @ np.asarray(self._view).reshape(4, 4).T
        )

    def _pixel(self, x: float, y: float) -> tuple[int, int]:
        clip = self._vp @ np.array([x, y, 0.0, 1.0])
        ndc = clip[:3] / clip[3]
        return (
            round((ndc[0] + 1.0) * 0.5 * self.width),
            round((1.0 - ndc[1]) * 0.5 * self.height),
        )

    def _render(self, obs: Observation | None) -> None:
        import cv2

        p, cid = self.plant._p, self.plant._cid
        _, _, rgba, _, _ = p.getCameraImage(
            self.width,
            self.height,
            viewMatrix=self._view,
            projectionMatrix=self._projection,
            renderer=p.ER_TINY_RENDERER,
            physicsClientId=cid,
        )
        frame = np.ascontiguousarray(
            np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)[:, :, :3]
        )
        goal = self._pixel(*self._course.goal_xy_m)
        edge = self._pixel(
            self._course.goal_xy_m[0] + self._course.acceptance_radius_m,
            self._course.goal_xy_m[1],
        )
        cv2.circle(frame, goal, max(2, abs(edge[0] - goal[0])), (40, 160, 40), 2, cv2.LINE_AA)
        cv2.drawMarker(frame, goal, (40, 160, 40), cv2.MARKER_STAR, 14, 2)
        cv2.drawMarker(
            frame, self._pixel(*self._course.start_xy_m), (0, 0, 0), cv2.MARKER_CROSS, 12, 2
        )
        if len(self._path) > 1:
            pts = np.array([self._pixel(x, y) for x, y in self._path], dtype=np.int32)
            cv2.polylines(frame, [pts], False, (30, 90, 220), 2, cv2.LINE_AA)
        t = 0.0 if obs is None else obs.time_s
        cv2.putText(frame, f"t = {t:5.2f} s", (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 2)
        self.frames.append(frame)

    # -- Plant: delegate, film after each tick ---------------------------------------------

    def _paint(self) -> None:
        p, cid, body = self.plant._p, self.plant._cid, self.plant._body
        for other in range(p.getNumBodies(physicsClientId=cid)):
            uid = p.getBodyUniqueId(other, physicsClientId=cid)
            if uid != body:
                p.changeVisualShape(
                    uid, -1, rgbaColor=FLOOR_RGBA, textureUniqueId=-1, physicsClientId=cid
                )
        for link in range(-1, p.getNumJoints(body, physicsClientId=cid)):
            colour = {self.plant._front_link: FRONT_RGBA, self.plant._rear_link: REAR_RGBA}.get(
                link, ROBOT_RGBA
            )
            p.changeVisualShape(body, link, rgbaColor=colour, physicsClientId=cid)

    def reset(self, seed: int) -> None:
        self.plant.reset(seed)
        self._paint()
        self.frames.clear()
        self._path.clear()
        self._next_frame_s = 0.0

    def observe(self) -> Observation:
        obs = self.plant.observe()
        if obs.markers_seen:
            c = 0.5 * (obs.front_xy + obs.rear_xy)
            self._path.append((float(c[0]), float(c[1])))
        if obs.time_s + 1e-9 >= self._next_frame_s:
            self._render(obs)
            self._next_frame_s += 1.0 / self.fps
        return obs

    def actuate(self, joint_targets_rad: np.ndarray) -> None:
        self.plant.actuate(joint_targets_rad)

    def advance(self, dt_s: float) -> None:
        self.plant.advance(dt_s)

    def stop(self) -> None:
        self.plant.stop()

    def close(self) -> None:
        self.plant.close()

    def recording(self) -> dict[str, Any]:
        return self.plant.recording()

    def write(self, path: Path, title: str) -> Path:
        return write_frames(self.frames, path, self.fps)


def recorded_video(
    stored: Any, terrain: Any, path: Path, fps: float, size: tuple[int, int], title: str
) -> Path:
    """An animated floor plot of a recorded run: the path so far, the robot's heading, time."""
    from allibot_cli.figures._style import pyplot

    plt = pyplot()
    tr = stored.trajectory
    if len(tr.t_s) == 0:
        raise UsageError(f"--video {path}: the run has no samples to film")
    course = terrain.course
    w, h = size
    fig, ax = plt.subplots(figsize=(w / 100, h / 100), dpi=100, constrained_layout=True)
    ax.add_patch(
        plt.Circle(course.goal_xy_m, course.acceptance_radius_m, color="tab:green", alpha=0.15)
    )
    ax.plot(*course.goal_xy_m, marker="*", color="tab:green", markersize=12)
    ax.plot(*course.start_xy_m, marker="o", color="black", markersize=6)
    ax.plot(tr.x_m, tr.y_m, color="0.8", linewidth=1)  # the whole path, faint
    (line,) = ax.plot([], [], color="tab:blue", linewidth=2)
    head = ax.quiver(
        [0],
        [0],
        [1],
        [0],
        color="tab:red",
        angles="xy",
        scale_units="xy",
        scale=12.0 / max(course.distance_m, 0.05),
        width=0.008,
    )
    xs = [*tr.x_m, *course.goal_xy_m[:1], course.start_xy_m[0]]
    ys = [*tr.y_m, course.goal_xy_m[1], course.start_xy_m[1]]
    pad = course.acceptance_radius_m + 0.05
    ax.set_xlim(np.nanmin(xs) - pad, np.nanmax(xs) + pad)
    ax.set_ylim(np.nanmin(ys) - pad, np.nanmax(ys) + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x along the course (m)")
    ax.set_ylabel("y, left (m)")
    ax.set_title(title)
    clock = ax.text(0.02, 0.95, "", transform=ax.transAxes, fontsize=10, va="top")
    for artist in (line, head, clock):
        artist.set_animated(True)
    # Blitting: the static plot is drawn once, each frame redraws only the moving artists.
    fig.canvas.draw()
    background = fig.canvas.copy_from_bbox(fig.bbox)
    frames = []
    for t in np.arange(0.0, float(tr.t_s[-1]) + 1e-9, 1.0 / fps):
        k = max(1, int(np.searchsorted(tr.t_s, t, side="right")))
        line.set_data(tr.x_m[:k], tr.y_m[:k])
        head.set_offsets([[tr.x_m[k - 1], tr.y_m[k - 1]]])
        head.set_UVC([math.cos(tr.heading_rad[k - 1])], [math.sin(tr.heading_rad[k - 1])])
        clock.set_text(f"t = {t:5.2f} s")
        fig.canvas.restore_region(background)
        for artist in (line, head, clock):
            ax.draw_artist(artist)
        frames.append(np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy())
    plt.close(fig)
    return write_frames(frames, path, fps)
