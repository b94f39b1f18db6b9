"""Pose2Sim's calibration file (`calibration/Calib*.toml`), read as our cameras and written in Pose2Sim's form.

One table per camera, then `[metadata]` (Pose2Sim's `toml_write`):
```
[cam01]
name = "cam01"
size = [ 1088.0, 1920.0]                                  width, height (pixels)
matrix = [ [ fx, 0.0, cx], [ 0.0, fy, cy], [ 0.0, 0.0, 1.0]]
distortions = [ k1, k2, p1, p2]                           OpenCV's order (a fifth number, k3, is accepted)
rotation = [ rx, ry, rz]                                  Rodrigues vector of R (world to camera)
translation = [ tx, ty, tz]                               T of x_cam = R x_world + T, in metres
fisheye = false
```
The world is Pose2Sim's, in metres; ours is the same frame in mm (z up). Fisheye cameras are refused: the core
models the plumb-bob lens only. Tables without a `matrix` (metadata, capture_volume, charuco, ...) are skipped.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from swarmtrack.camera import Camera, rodrigues
from swarmtrack.datasets.named_camera import NamedCamera
from swarmtrack.errors import FormatError
from swarmtrack.textfiles import write_atomically

MM_PER_M = 1000.0


def _numbers(path, name, table, key, shape):
    if key not in table:
        raise FormatError(path, f"camera [{name}]: no '{key}' entry")
    try:
        value = np.array(table[key], dtype=float)
    except (TypeError, ValueError):
        raise FormatError(path, f"camera [{name}]: '{key}' must hold numbers, got {table[key]!r}") from None
    if value.shape not in shape:
        want = " or ".join("x".join(map(str, s)) for s in shape)
        raise FormatError(path, f"camera [{name}]: '{key}' has shape {'x'.join(map(str, value.shape))}, "
                                f"expected {want}")
    if not np.all(np.isfinite(value)):
        raise FormatError(path, f"camera [{name}]: '{key}' has a value that is not finite")
    return value


def read_calibration_toml(path) -> list:
    """The cameras of a Pose2Sim calibration .toml, as NamedCamera (mm), in the file's order."""
    import tomllib
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise FormatError(path, "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise FormatError(path, f"cannot read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise FormatError(path, f"not valid TOML: {exc}") from None
    cameras = []
    for key, table in data.items():
        if not isinstance(table, dict) or "matrix" not in table:
            continue
        name = str(table.get("name", key))
        if table.get("fisheye", False):
            raise FormatError(path, f"camera [{key}]: fisheye = true; only the plumb-bob (pinhole + radial / "
                                    "tangential) lens model is supported")
        size = _numbers(path, key, table, "size", [(2,)])
        K = _numbers(path, key, table, "matrix", [(3, 3)])
        dist = _numbers(path, key, table, "distortions", [(4,), (5,)])
        rvec = _numbers(path, key, table, "rotation", [(3,)])
        t = _numbers(path, key, table, "translation", [(3,)])
        width, height = (int(round(v)) for v in size)
        if width <= 0 or height <= 0:
            raise FormatError(path, f"camera [{key}]: size {width} x {height} must be positive")
        if K[1, 0] != 0 or K[2, 0] != 0 or K[2, 1] != 0 or K[2, 2] != 1:
            raise FormatError(path, f"camera [{key}]: matrix must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]]")
        import cv2
        R = cv2.Rodrigues(rvec.reshape(3, 1))[0]
        try:
            cam = Camera(fx=K[0, 0], fy=K[1, 1], cx=K[0, 2], cy=K[1, 2], alpha=K[0, 1] / K[0, 0],
                         dist=list(dist) + [0.0] * (5 - len(dist)), R=R, T=t * MM_PER_M, width=width, height=height)
        except ValueError as exc:
            raise FormatError(path, f"camera [{key}]: {str(exc).removeprefix('camera: ')}") from None
        cameras.append(NamedCamera(name, cam, (width, height)))
    if not cameras:
        raise FormatError(path, "no camera table (a table with 'matrix', 'distortions', 'rotation', 'translation')")
    return cameras


def write_calibration_toml(path, cameras) -> None:
    """Write NamedCameras in Pose2Sim's calibration form (metres; k3 dropped when it is 0, as Pose2Sim writes 4)."""
    def vec(xs):
        return "[ " + ", ".join(repr(float(x)) for x in xs) + "]"
    out = []
    for nc in cameras:
        cam = nc.camera
        k1, k2, p1, p2, k3 = (float(x) for x in cam.dist)
        dist = [k1, k2, p1, p2] + ([k3] if k3 else [])
        K = np.asarray(cam.K)
        out.append(f"[{nc.name}]\nname = \"{nc.name}\"\nsize = {vec(nc.size)}\n"
                   f"matrix = [ {vec(K[0])}, {vec(K[1])}, {vec(K[2])}]\n"
                   f"distortions = {vec(dist)}\nrotation = {vec(rodrigues(cam.R))}\n"
                   f"translation = {vec(np.asarray(cam.T) / MM_PER_M)}\nfisheye = false\n\n")
    out.append("[metadata]\nadjusted = false\nerror = 0.0\n")
    write_atomically(path, "".join(out))
