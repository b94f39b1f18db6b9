"""Qualisys QTM calibration export (`.qca.txt`, XML): read it as our cameras, and write one (for tests and export).

```
<calibration ...>
  <cameras>
    <camera active="1" serial="cam01" viewrotation="0" ...>
      <fov_video left="0" top="0" right="1087" bottom="1919"/>        pixels of the recorded image
      <fov_video_max left="0" top="0" right="1087" bottom="1919"/>    the whole sensor
      <transform x= y= z= r11= .. r33=/>                               camera centre (mm), rotation M
      <intrinsic focalLengthU= focalLengthV= centerPointU= centerPointV= sensorMinU= sensorMaxU= ...
                 skew= radialDistortion1..3= tangentalDistortion1..2=/>
    </camera> ...
```

Conventions, each checked against the Pose2Sim demo's images (docs/data-formats.md#pose2sim-projects):
- `x y z` is the camera centre in the world, mm; the rows of M = [[r11 r12 r13], ...] are the camera's axes in
  world coordinates (M maps world to camera) for a camera that looks down its -z axis with y up, so OpenCV's
  rotation is `R = diag(1, -1, -1) M` and `T = -R c`.
- Focal lengths and the principal point are in sub-pixels: `(sensorMaxU - sensorMinU)` sub-pixels span the
  sensor's pixel range `fov_video_max right - left` (64 per pixel on the demo's cameras); the principal point is
  relative to the sensor, so the recorded window's `left`/`top` are subtracted.
- The distortion coefficients are dimensionless (normalised image coordinates), used as they are (Pose2Sim's
  converter divides them by 64 as well; the demo's checkerboards fit better without that).
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from swarmtrack.camera import Camera
from swarmtrack.datasets.named_camera import NamedCamera
from swarmtrack.errors import FormatError
from swarmtrack.textfiles import read_xml, write_atomically

# OpenCV's camera looks down +z with y down; Qualisys' down -z with y up.
_FLIP = np.diag([1.0, -1.0, -1.0])
DEFAULT_SUBPIXELS = 64.0



def _attrs(path, cam_name, element, tag, keys):
    if element is None:
        raise FormatError(path, f"camera {cam_name!r}: no <{tag}> element; each <camera> needs one")
    out = {}
    for k in keys:
        text = element.get(k)
        if text is None:
            raise FormatError(path, f"camera {cam_name!r}: <{tag}> lacks the attribute {k}")
        try:
            out[k] = float(text)
        except ValueError:
            raise FormatError(path, f"camera {cam_name!r}: <{tag}> {k}={text!r} is not a number") from None
        if not np.isfinite(out[k]):
            raise FormatError(path, f"camera {cam_name!r}: <{tag}> {k}={text!r} is not finite")
    return out


_WINDOW = ("left", "top", "right", "bottom")
_INTRINSIC = ("focalLengthU", "focalLengthV", "centerPointU", "centerPointV", "radialDistortion1",
              "radialDistortion2", "tangentalDistortion1", "tangentalDistortion2")
_TRANSFORM = ("x", "y", "z") + tuple(f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))


def _optional(element, key, default):
    try:
        return float(element.get(key, default))
    except (TypeError, ValueError):
        return default


def read_qca(path) -> list:
    """The active cameras of a .qca.txt file, as NamedCamera, in the file's order (mm, world z up)."""
    path = Path(path)
    root = read_xml(path, "a Qualisys calibration")
    elements = root.findall("cameras/camera")
    if root.tag != "calibration" or not elements:
        raise FormatError(path, "not a Qualisys calibration (expected <calibration><cameras><camera ...>)")
    cameras = []
    for k, el in enumerate(elements):
        name = el.get("serial") or f"camera{k + 1}"
        if el.get("active", "1").strip() == "0":
            continue
        rotation = _optional(el, "viewrotation", 0.0)
        if rotation != 0:
            raise FormatError(path, f"camera {name!r}: viewrotation={rotation:g} (rotated video) is not supported; "
                                    "only upright cameras (viewrotation 0)")
        window = _attrs(path, name, el.find("fov_video"), "fov_video", _WINDOW)
        sensor_el = el.find("fov_video_max")
        sensor = _attrs(path, name, sensor_el, "fov_video_max", _WINDOW) if sensor_el is not None else None
        intr_el = el.find("intrinsic")
        intr = _attrs(path, name, intr_el, "intrinsic", _INTRINSIC)
        tr = _attrs(path, name, el.find("transform"), "transform", _TRANSFORM)
        scale = DEFAULT_SUBPIXELS
        if sensor is not None and "sensorMaxU" in intr_el.attrib and sensor["right"] > sensor["left"]:
            scale = (_optional(intr_el, "sensorMaxU", 0) - _optional(intr_el, "sensorMinU", 0)) / \
                (sensor["right"] - sensor["left"])
            if not scale > 0:
                raise FormatError(path, f"camera {name!r}: sensorMaxU - sensorMinU must be positive "
                                        "(the sensor's extent in sub-pixels)")
        width = int(round(window["right"] - window["left"] + 1))
        height = int(round(window["bottom"] - window["top"] + 1))
        if width <= 0 or height <= 0:
            raise FormatError(path, f"camera {name!r}: <fov_video> gives an empty image ({width} x {height})")
        M = np.array([[tr[f"r{i}{j}"] for j in (1, 2, 3)] for i in (1, 2, 3)])
        if not np.allclose(M @ M.T, np.eye(3), atol=1e-4) or np.linalg.det(M) < 0:
            raise FormatError(path, f"camera {name!r}: <transform> r11..r33 is not a rotation matrix")
        R = _FLIP @ M
        centre = np.array([tr["x"], tr["y"], tr["z"]])
        fx, fy = intr["focalLengthU"] / scale, intr["focalLengthV"] / scale
        dist = [intr["radialDistortion1"], intr["radialDistortion2"], intr["tangentalDistortion1"],
                intr["tangentalDistortion2"], _optional(intr_el, "radialDistortion3", 0.0)]
        try:
            cam = Camera(fx=fx, fy=fy, cx=intr["centerPointU"] / scale - window["left"],
                         cy=intr["centerPointV"] / scale - window["top"],
                         alpha=_optional(intr_el, "skew", 0.0) / intr["focalLengthU"], dist=dist, R=R,
                         T=-R @ centre, width=width, height=height)
        except ValueError as exc:
            raise FormatError(path, f"camera {name!r}: {str(exc).removeprefix('camera: ')}") from None
        cameras.append(NamedCamera(name, cam, (width, height)))
    if not cameras:
        raise FormatError(path, "no active camera (every <camera> has active=\"0\")")
    return cameras


def write_qca(path, cameras, subpixels=DEFAULT_SUBPIXELS) -> None:
    """Write NamedCameras as a .qca.txt file (the form read_qca reads; sensor = the image)."""
    root = ET.Element("calibration", {"source": "swarmtrack", "type": "regular"})
    group = ET.SubElement(root, "cameras")
    for nc in cameras:
        cam, (w, h) = nc.camera, nc.size
        el = ET.SubElement(group, "camera", {"active": "1", "serial": nc.name, "viewrotation": "0",
                                             "model": "none"})
        window = {"left": "0", "top": "0", "right": str(int(w) - 1), "bottom": str(int(h) - 1)}
        ET.SubElement(el, "fov_video", window)
        ET.SubElement(el, "fov_video_max", window)
        M = _FLIP @ np.asarray(cam.R)
        centre = np.asarray(cam.centre)
        attrs = {k: repr(float(v)) for k, v in zip("xyz", centre)}
        attrs.update({f"r{i + 1}{j + 1}": repr(float(M[i, j])) for i in range(3) for j in range(3)})
        ET.SubElement(el, "transform", attrs)
        k1, k2, p1, p2, k3 = (float(x) for x in cam.dist)
        ET.SubElement(el, "intrinsic", {
            "focalLengthU": repr(cam.fx * subpixels), "focalLengthV": repr(cam.fy * subpixels),
            "centerPointU": repr(cam.cx * subpixels), "centerPointV": repr(cam.cy * subpixels),
            "sensorMinU": "0", "sensorMaxU": repr((int(w) - 1) * subpixels),
            "sensorMinV": "0", "sensorMaxV": repr((int(h) - 1) * subpixels),
            "skew": repr(cam.alpha * cam.fx * subpixels),
            "radialDistortion1": repr(k1), "radialDistortion2": repr(k2), "radialDistortion3": repr(k3),
            "tangentalDistortion1": repr(p1), "tangentalDistortion2": repr(p2)})
    ET.indent(root)
    write_atomically(path, "<?xml version='1.0' encoding='ASCII'?>\n" + ET.tostring(root, encoding="unicode") + "\n")
