"""Cameras of the skybox: the viewer's rotation, the cube-face views and the projection.

docs/original.md section 1: ModelView = rotate(angleX about y) * rotate(angleY about x)
(glm::rotate order, radians). refrender reads that matrix as the camera's
orientation (camera-to-world): its columns are the camera's right, up and back
axes in world space, which is exactly what the original's ComputeVector uses
(``dir = -mv[2] + mv[0]*Ind.x + mv[1]*Ind.y``). Geometry drawn for the same
camera therefore uses the inverse, ``view = mv^T``, so that the final pass and
the animated objects agree pixel for pixel (docs/scene.md).

Cube faces (GL 4.3 §8.13, table 8.18): face i is rendered with
lookAt(0, dir_i, up_i) and a 90-degree projection so that window +x runs along
s_c and window +y along t_c; a later texture(cube, d) then returns what was
rendered in direction d (docs/scene.md, "Camera and cube faces").

All matrices are built in float64, column vectors (``clip = P @ V @ x``), from
``math`` (libm) so they are the same on every run; products of matrices are taken in
float64 too, and each uniform is rounded to float32 once, when it is packed
(docs/scene.md, "Camera and cube faces").
"""

from __future__ import annotations

import math

# The camera's limits, as every surface that takes a camera checks them (the CLI's --yaw and
# --pitch, serve, sweep files, run.json): degrees.
PITCH_MAX = 90.0  # straight up or down; beyond, the view would turn upside down
YAW_MAX = 360.0  # a full turn either way

import numpy as np

# (direction, up) per cube face, GL face order +X, -X, +Y, -Y, +Z, -Z (docs/scene.md)
CUBE_FACE_VIEWS = (
    ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
    ((-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
    ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    ((0.0, -1.0, 0.0), (0.0, 0.0, -1.0)),
    ((0.0, 0.0, 1.0), (0.0, -1.0, 0.0)),
    ((0.0, 0.0, -1.0), (0.0, -1.0, 0.0)),
)

NEAR = 0.5
FAR = 2000.0


def rotate(angle: float, axis: tuple[float, float, float]) -> np.ndarray:
    """glm::rotate(mat4(1), angle, axis): rotation by ``angle`` radians about a unit axis."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    m = np.identity(4)
    m[:3, :3] = [
        [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
        [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
        [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
    ]
    return m


def model_view(yaw_deg: float = 0.0, pitch_deg: float = 0.0) -> np.ndarray:
    """The original's ModelView: rotate(angleX about y) * rotate(angleY about x).

    yaw > 0 turns the view to the left (counter-clockwise seen from above),
    pitch > 0 looks up. Returned as float64 4x4.
    """
    return rotate(math.radians(yaw_deg), (0.0, 1.0, 0.0)) @ rotate(math.radians(pitch_deg), (1.0, 0.0, 0.0))


def view_from_model_view(mv: np.ndarray) -> np.ndarray:
    """World-to-eye matrix of the camera whose orientation is ``mv`` (a rotation: its transpose)."""
    v = np.identity(4)
    v[:3, :3] = np.asarray(mv, np.float64)[:3, :3].T
    return v


def look_at(eye, center, up) -> np.ndarray:
    """glm::lookAt (right-handed, camera looks down -z)."""
    eye, center, up = (np.asarray(a, dtype=np.float64) for a in (eye, center, up))
    f = center - eye
    f /= math.sqrt(float(f @ f))
    s = np.cross(f, up)
    s /= math.sqrt(float(s @ s))
    u = np.cross(s, f)
    m = np.identity(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = [-(s @ eye), -(u @ eye), f @ eye]
    return m


def perspective(fovy_deg: float = 90.0, aspect: float = 1.0, near: float = NEAR, far: float = FAR) -> np.ndarray:
    """glm::perspective (OpenGL clip space, z in [-w, w])."""
    f = 1.0 / math.tan(math.radians(fovy_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def cube_face_view(face: int) -> np.ndarray:
    """World-to-eye matrix that renders cube face ``face`` (0..5, GL order) from the origin."""
    direction, up = CUBE_FACE_VIEWS[face]
    return look_at((0.0, 0.0, 0.0), direction, up)
