"""``rgb_array`` frames of every uavgym env: a light drawing rasterised with numpy (no plotting library).

A frame is ``(FRAME_HEIGHT, FRAME_WIDTH, 3)`` uint8 in two panels and a strip:

- left, the vehicle seen by a fixed oblique camera (z up): a quadrotor as its four arms and rotor discs
  (the front rotors red), a fixed-wing aircraft as fuselage, wing and tails, and a short stick along the
  body's up axis. Its reference is drawn in orange: the reference attitude as an orange copy of the
  vehicle, the reference position as an orange cross. For a plant that tracks a position the camera
  follows the reference (the ground grid, 1 m squares, moves under it) and grey lines drop the vehicle, the
  reference and the payload onto the ground; an attitude-only plant is drawn at the centre. A slung
  payload is a brown disc on a black cable;
- right, the tracking error of each channel (rad or m) as a horizontal bar on a logarithmic scale: no bar
  below 1e-4, the full half-width at 1, faint ticks at 1e-3, 1e-2 and 1e-1, left of the centre line for a
  negative error;
- bottom, the episode's progress (time over the scenario's duration) as a dark strip.

Each env builds a :class:`Scene` from its truth (``BatchEnv._scene``) and :func:`draw` turns it into pixels,
so a copy of a vector env is drawn exactly as the single env with the same state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

FRAME_WIDTH = 320
"""Frame width (px)."""
FRAME_HEIGHT = 240
"""Frame height (px)."""
VIEW = 240
"""Side of the square vehicle panel (px); the error bars fill the rest of the width."""
STRIP = 6
"""Height of the progress strip at the bottom (px)."""

BACKGROUND = (246, 246, 246)
GRID = (214, 214, 214)
SHADOW = (170, 170, 170)
BODY = (40, 60, 120)
FRONT = (200, 40, 40)
REFERENCE = (240, 140, 20)
CABLE = (20, 20, 20)
PAYLOAD = (130, 80, 30)
BAR = (60, 110, 190)
PROGRESS = (70, 70, 70)

ERROR_FLOOR = 1e-4
"""Tracking errors below this (rad or m) draw no bar."""
ERROR_DECADES = 4
"""Decades from :data:`ERROR_FLOOR` to a full bar (1e-4 .. 1)."""

_AZIMUTH, _ELEVATION = math.radians(-135.0), math.radians(25.0)
"""Camera direction: behind the vehicle and to its right (x forward, y left), 25 degrees above the horizon."""


@dataclass(frozen=True)
class Scene:
    """What one frame shows, in a world frame with x forward, y left, z up (m, rad).

    :param body: ``"quadrotor"`` or ``"fixed-wing"``
    :param attitude: the vehicle's body-to-world rotation (3, 3)
    :param errors: the tracking error of each channel (rad or m)
    :param progress: time over the scenario's duration, clipped to [0, 1]
    :param position: the vehicle's position (3,), or None for an attitude-only plant (drawn at the centre)
    :param reference_attitude: the reference attitude as a rotation (3, 3), or None
    :param reference_position: the reference position (3,), or None; the camera centres on it
    :param load_position: a slung payload's position (3,), or None
    :param view_radius: half-width of the world shown around the reference position (m)
    """

    body: str
    attitude: np.ndarray
    errors: np.ndarray
    progress: float
    position: np.ndarray | None = None
    reference_attitude: np.ndarray | None = None
    reference_position: np.ndarray | None = None
    load_position: np.ndarray | None = None
    view_radius: float = 3.0


def euler_rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """The z-y-x Euler rotation Rz(psi) Ry(theta) Rx(phi) (3, 3), body to world."""
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return np.array([
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ])


FLIP = np.diag([1.0, -1.0, -1.0])
"""From an aerospace frame (x forward, y right, z down) to the drawing's (x forward, y left, z up) and back."""


def aerospace_rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """The drawing's rotation of aerospace Euler angles (roll right-wing-down, pitch nose-up, yaw clockwise
    seen from above)."""
    return FLIP @ euler_rotation(phi, theta, psi) @ FLIP


def rotation_to(direction: Sequence[float]) -> np.ndarray:
    """The smallest rotation that turns the body's up axis onto ``direction`` (identity for a zero vector)."""
    d = np.asarray(direction, dtype=float)
    norm = float(np.linalg.norm(d))
    if not np.isfinite(norm) or norm == 0.0:
        return np.eye(3)
    d = d / norm
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, d)
    s, c = float(np.linalg.norm(axis)), float(d[2])
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


class Canvas:
    """An RGB image with the few primitives the frames need (pixel coordinates, y down).

    :param height: image height (px)
    :param width: image width (px)
    """

    def __init__(self, height: int, width: int) -> None:
        self.image = np.empty((height, width, 3), dtype=np.uint8)
        self.image[:] = BACKGROUND

    def line(self, a: Sequence[float], b: Sequence[float], color: tuple[int, int, int], width: int = 1) -> None:
        """A segment from ``a`` to ``b`` (x, y), ``width`` px thick; parts outside the image are dropped."""
        clipped = self._clip(float(a[0]), float(a[1]), float(b[0]), float(b[1]), width)
        if clipped is None:
            return
        x0, y0, x1, y1 = clipped
        n = int(max(abs(x1 - x0), abs(y1 - y0))) + 1
        xs = np.rint(np.linspace(x0, x1, n + 1)).astype(np.int64)
        ys = np.rint(np.linspace(y0, y1, n + 1)).astype(np.int64)
        offsets = range(-(width // 2), width - width // 2)
        for dx in offsets:
            for dy in offsets:
                self._plot(xs + dx, ys + dy, color)

    def polyline(self, points: np.ndarray, color: tuple[int, int, int], width: int = 1) -> None:
        """Segments through ``points`` (K, 2), in order."""
        for a, b in zip(points[:-1], points[1:]):
            self.line(a, b, color, width)

    def disk(self, center: Sequence[float], radius: float, color: tuple[int, int, int]) -> None:
        """A filled disc."""
        cx, cy = center
        if not (math.isfinite(cx) and math.isfinite(cy)):
            return
        h, w = self.image.shape[:2]
        x0, x1 = max(int(cx - radius), 0), min(int(cx + radius) + 1, w)
        y0, y1 = max(int(cy - radius), 0), min(int(cy + radius) + 1, h)
        if x0 >= x1 or y0 >= y1:
            return
        yy, xx = np.mgrid[y0:y1, x0:x1]
        inside = (xx - cx) ** 2 + (yy - cy) ** 2 <= radius**2
        self.image[y0:y1, x0:x1][inside] = color

    def rectangle(self, x0: int, y0: int, x1: int, y1: int, color: tuple[int, int, int]) -> None:
        """A filled rectangle [x0, x1) x [y0, y1), clipped to the image."""
        h, w = self.image.shape[:2]
        x0, x1, y0, y1 = max(x0, 0), min(x1, w), max(y0, 0), min(y1, h)
        if x0 < x1 and y0 < y1:
            self.image[y0:y1, x0:x1] = color

    def _clip(self, x0: float, y0: float, x1: float, y1: float, margin: int) -> tuple[float, float, float, float] | None:
        """The part of the segment inside the image (widened by ``margin``), or None (Liang-Barsky)."""
        if not all(map(math.isfinite, (x0, y0, x1, y1))):
            return None
        h, w = self.image.shape[:2]
        dx, dy = x1 - x0, y1 - y0
        lo, hi = 0.0, 1.0
        for p, q in ((-dx, x0 + margin), (dx, w - 1 + margin - x0), (-dy, y0 + margin), (dy, h - 1 + margin - y0)):
            if p == 0.0:
                if q < 0.0:
                    return None
                continue
            r = q / p
            if p < 0.0:
                lo = max(lo, r)
            else:
                hi = min(hi, r)
            if lo > hi:
                return None
        return x0 + lo * dx, y0 + lo * dy, x0 + hi * dx, y0 + hi * dy

    def _plot(self, xs: np.ndarray, ys: np.ndarray, color: tuple[int, int, int]) -> None:
        h, w = self.image.shape[:2]
        keep = (xs >= 0) & (xs < w) & (ys >= 0) & (ys < h)
        self.image[ys[keep], xs[keep]] = color


class _Camera:
    """The oblique orthographic camera of the vehicle panel: world point -> pixel."""

    def __init__(self, center: np.ndarray, radius: float) -> None:
        c = np.array([math.cos(_ELEVATION) * math.cos(_AZIMUTH), math.cos(_ELEVATION) * math.sin(_AZIMUTH),
                      math.sin(_ELEVATION)])
        forward = -c
        self.right = np.cross(forward, [0.0, 0.0, 1.0])
        self.right /= np.linalg.norm(self.right)
        self.up = np.cross(self.right, forward)
        self.center = center
        self.scale = 0.42 * VIEW / radius

    def __call__(self, points: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(points) - self.center
        return np.stack([VIEW / 2 + self.scale * (p @ self.right), VIEW / 2 - self.scale * (p @ self.up)], axis=1)


def _circle(radius: float, center: Sequence[float], count: int = 14) -> np.ndarray:
    """A closed polygon of ``count`` sides in the body's xy-plane (its first point repeated at the end)."""
    a = np.linspace(0.0, 2 * math.pi, count + 1)
    return np.stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a), np.zeros(count + 1)], axis=1)


def _quadrotor(size: float) -> list[tuple[np.ndarray, bool]]:
    """Body-frame polylines of a quadrotor in X form (arm length ``size``): (points, is_front)."""
    d = size / math.sqrt(2.0)
    parts = []
    for sx, sy in ((1, 1), (1, -1), (-1, -1), (-1, 1)):
        tip = np.array([sx * d, sy * d, 0.0])
        parts.append((np.stack([np.zeros(3), tip]), sx > 0))
        parts.append((_circle(0.45 * size, tip), sx > 0))
    parts.append((np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.5 * size]]), False))
    return parts


def _fixed_wing_attitude(size: float) -> list[tuple[np.ndarray, bool]]:
    """Body-frame polylines of a fixed-wing aircraft (half span ``size``): (points, is_front)."""
    s = size
    return [
        (np.array([[0.9, 0.0, 0.0], [-0.9, 0.0, 0.0]]) * s, False),
        (np.array([[0.25, -1.0, 0.0], [0.25, 1.0, 0.0], [0.0, 1.0, 0.0], [-0.1, 0.0, 0.0], [0.0, -1.0, 0.0]]) * s, False),
        (np.array([[-0.7, -0.4, 0.0], [-0.7, 0.4, 0.0], [-0.85, 0.4, 0.0], [-0.85, -0.4, 0.0]]) * s, False),
        (np.array([[-0.7, 0.0, 0.0], [-0.9, 0.0, 0.4], [-0.9, 0.0, 0.0]]) * s, False),
        (np.array([[0.9, 0.0, 0.0], [0.6, 0.0, 0.0]]) * s, True),
        (np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.4]]) * s, False),
    ]


BODIES = {"quadrotor": _quadrotor, "fixed-wing": _fixed_wing_attitude}


def _draw_body(canvas: Canvas, camera: _Camera, body: str, rotation: np.ndarray, at: np.ndarray, size: float,
               color: tuple[int, int, int] | None, width: int) -> None:
    """The vehicle's outline at ``at``; ``color`` None: the body colour with the front marked."""
    for points, front in BODIES[body](size):
        world = points @ rotation.T + at
        canvas.polyline(camera(world), color or (FRONT if front else BODY), width)


def _draw_ground(canvas: Canvas, camera: _Camera, center: np.ndarray, radius: float) -> None:
    ground = center[2] - radius
    lo, hi = center[:2] - radius, center[:2] + radius
    for axis in (0, 1):
        for value in np.arange(math.ceil(lo[axis]), math.floor(hi[axis]) + 1):
            a, b = np.empty(3), np.empty(3)
            a[axis] = b[axis] = value
            a[1 - axis], b[1 - axis] = lo[1 - axis], hi[1 - axis]
            a[2] = b[2] = ground
            canvas.line(*camera(np.stack([a, b])), GRID)


def _drop(canvas: Canvas, camera: _Camera, point: np.ndarray, ground: float) -> None:
    """A grey line from ``point`` down to the ground and a dot where it lands (a depth cue)."""
    foot = np.array([point[0], point[1], ground])
    top, bottom = camera(np.stack([point, foot]))
    canvas.line(top, bottom, SHADOW)
    canvas.disk(bottom, 2.0, SHADOW)


def _draw_errors(canvas: Canvas, errors: np.ndarray) -> None:
    x0, x1 = VIEW + 8, FRAME_WIDTH - 8
    mid, half = (x0 + x1) // 2, (x1 - x0) // 2
    top, bottom = 8, FRAME_HEIGHT - STRIP - 8
    canvas.line((mid, top), (mid, bottom), SHADOW)
    for decade in range(1, ERROR_DECADES):
        for side in (-1, 1):
            x = mid + side * half * decade / ERROR_DECADES
            canvas.line((x, top), (x, bottom), GRID)
    n = max(len(errors), 1)
    pitch = (bottom - top) / n
    for i, e in enumerate(errors):
        if not math.isfinite(e):
            length = half
        else:
            length = half * min(max(math.log10(max(abs(e), 1e-300) / ERROR_FLOOR) / ERROR_DECADES, 0.0), 1.0)
        y0 = int(top + i * pitch + 0.2 * pitch)
        y1 = int(top + (i + 1) * pitch - 0.2 * pitch)
        if e < 0:
            canvas.rectangle(int(mid - length), y0, mid, max(y1, y0 + 1), BAR)
        else:
            canvas.rectangle(mid, y0, int(mid + length) + 1, max(y1, y0 + 1), BAR)


def draw(scene: Scene) -> np.ndarray:
    """The frame of ``scene``: ``(FRAME_HEIGHT, FRAME_WIDTH, 3)`` uint8 (see the module docstring)."""
    canvas = Canvas(FRAME_HEIGHT, FRAME_WIDTH)
    tracks_position = scene.position is not None
    if tracks_position:
        center = np.asarray(scene.reference_position if scene.reference_position is not None else scene.position, float)
        radius = scene.view_radius
        camera = _Camera(center, radius)
        size = 0.16 * radius
        _draw_ground(canvas, camera, center, radius)
        ground = center[2] - radius
        for point in (scene.position, scene.reference_position, scene.load_position):
            if point is not None:
                _drop(canvas, camera, np.asarray(point, float), ground)
        at = np.asarray(scene.position, float)
        reference_at = center
    else:
        camera = _Camera(np.zeros(3), 1.0)
        size, at, reference_at = 0.6, np.zeros(3), np.zeros(3)
    if scene.reference_position is not None:
        c = camera(np.asarray(scene.reference_position, float))[0]
        canvas.line((c[0] - 6, c[1] - 6), (c[0] + 6, c[1] + 6), REFERENCE, 2)
        canvas.line((c[0] - 6, c[1] + 6), (c[0] + 6, c[1] - 6), REFERENCE, 2)
    if scene.reference_attitude is not None:
        _draw_body(canvas, camera, scene.body, scene.reference_attitude, reference_at, size, REFERENCE, 1)
    if scene.load_position is not None:
        cable = camera(np.stack([at, np.asarray(scene.load_position, float)]))
        canvas.line(cable[0], cable[1], CABLE)
        canvas.disk(cable[1], 5.0, PAYLOAD)
    _draw_body(canvas, camera, scene.body, scene.attitude, at, size, None, 2)
    canvas.rectangle(VIEW, 0, VIEW + 1, FRAME_HEIGHT - STRIP, GRID)
    _draw_errors(canvas, np.asarray(scene.errors, dtype=float).ravel())
    canvas.rectangle(0, FRAME_HEIGHT - STRIP, int(round(FRAME_WIDTH * min(max(scene.progress, 0.0), 1.0))),
                     FRAME_HEIGHT, PROGRESS)
    return canvas.image
