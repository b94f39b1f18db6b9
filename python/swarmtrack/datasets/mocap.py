"""HumanEva motion capture: the `.mat` cache and `.c3d` files, the missing-marker rule, interpolation to video
frames, and the 20 limb endpoints (hence the 15 evaluation markers) built from Plug-in-Gait points.

Missing-marker rule: a point stored as exactly (0, 0, 0) is missing (and, in .c3d, a point with a negative
residual). A pose at a (fractional, 1-based) mocap position uses the two bracketing mocap frames; it is valid
only when every needed point, and every one of the 39 Plug-in-Gait physical markers that the file has (the
official validity check), is present in both. Invalid poses are all-NaN.

Label -> endpoint mapping (labels looked up by suffix, so `RL:PELO` matches `PELO`). HumanEva's Plug-in-Gait
output gives each segment an origin `xxO` and axis points; the official code places joints at segment origins:
| endpoint            | from                                                                |
|---------------------|---------------------------------------------------------------------|
| torsoDistal         | PELO (pelvis origin)                                                |
| torsoProximal       | PELO + abs(TRXO - PELO) * unit(PELP - PELO): the torso top along the pelvis axis |
| headProximal        | TRXO (thorax origin = base of the neck; the official JOINT_CENTER_HEAD) |
| headDistal          | TRXO + head_length * unit(HEDP - HEDO) (official head length 316.103 mm) |
| upper{L,R}ArmProximal | {L,R}CLO (clavicle origin = shoulder joint)                       |
| upper{L,R}ArmDistal, lower{L,R}ArmProximal | {L,R}HUO (humerus origin = elbow)          |
| lower{L,R}ArmDistal | {L,R}RAO (radius origin = wrist)                                    |
| upper{L,R}LegProximal | {L,R}FEP (femur proximal point = hip joint centre)                |
| upper{L,R}LegDistal, lower{L,R}LegProximal | {L,R}FEO (femur origin = knee)             |
| lower{L,R}LegDistal | {L,R}TIO (tibia origin = ankle)                                     |
So the pair markers: neck = (torsoProximal, headProximal), which differ when the thorax bends against the
pelvis; elbows and knees = (upper distal, lower proximal), which coincide here. (The official code also
shifts the pelvis 50 mm and tilts pelvis and upper arms by subject-specific angles from the `.mp` file; that
refinement needs the subject's measurements and is not applied.)
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from swarmtrack.errors import FormatError
from swarmtrack.evaluation import ENDPOINT_NAMES

HEAD_LENGTH_MM = 316.103   # the official fixed head length (lengths(18) in mocap_stream/cur_frame.m)

REQUIRED_LABELS = ("PELO", "PELP", "TRXO", "HEDO", "HEDP", "LCLO", "LHUO", "LRAO", "RCLO", "RHUO", "RRAO",
                   "LFEP", "LFEO", "LTIO", "RFEP", "RFEO", "RTIO")

# The physical markers whose loss makes the official code mark a frame invalid (cur_frame.m).
PHYSICAL_MARKERS = ("RASI", "LASI", "LPSI", "RELB", "STRN", "LTHI", "LWRA", "LELB", "T10", "RWRA", "RUPA", "RKNE",
                    "RBAK", "LKNE", "CLAV", "RSHO", "LSHO", "C7", "RTIB", "LTIB", "LBHD", "RBHD", "RFHD", "LFHD",
                    "LANK", "LHEE", "RANK", "LTOE", "RTOE", "RHEE", "LFIN", "RFRM|RFRA", "LFRM|LFRA", "RWRB",
                    "RFIN", "LWRB", "RTHI", "LUPA", "RPSI")

# endpoint -> label(s); the two computed endpoints are handled in `endpoints`.
_DIRECT = {"torsoDistal": "PELO", "headProximal": "TRXO",
           "upperLArmProximal": "LCLO", "upperLArmDistal": "LHUO", "lowerLArmProximal": "LHUO",
           "lowerLArmDistal": "LRAO",
           "upperRArmProximal": "RCLO", "upperRArmDistal": "RHUO", "lowerRArmProximal": "RHUO",
           "lowerRArmDistal": "RRAO",
           "upperLLegProximal": "LFEP", "upperLLegDistal": "LFEO", "lowerLLegProximal": "LFEO",
           "lowerLLegDistal": "LTIO",
           "upperRLegProximal": "RFEP", "upperRLegDistal": "RFEO", "lowerRLegProximal": "RFEO",
           "lowerRLegDistal": "RTIO"}


def _bare(label: str) -> str:
    return str(label).strip().upper()


def find_label(labels, name):
    """Index of the label called name, matched by suffix (`RL:PELO` is `PELO`); None when absent."""
    name = name.upper()
    bare = [_bare(l) for l in labels]
    for i, l in enumerate(bare):            # an exact name (after any prefix) wins over a longer suffix match
        if l.rsplit(":", 1)[-1] == name:
            return i
    for i, l in enumerate(bare):
        if l.endswith(name):
            return i
    return None


@dataclass
class Mocap:
    """One mocap trial: labels and points (F, P, 3) mm with NaN where missing; frames numbered 1.. (1-based)."""
    path: Path
    labels: list
    points: np.ndarray
    rate: float = 120.0

    @property
    def n_frames(self) -> int:
        return len(self.points)

    def indices(self, names):
        """Indices of the named labels; one FormatError listing every missing one."""
        idx = [find_label(self.labels, n) for n in names]
        missing = [n for n, i in zip(names, idx) if i is None]
        if missing:
            raise FormatError(self.path, f"mocap labels missing: {', '.join(missing)} (needed for the 15 evaluation "
                                         f"markers; the file has {len(self.labels)} labels)")
        return idx

    def sample(self, positions, names) -> np.ndarray:
        """The named points at fractional 1-based mocap positions, (T, len(names), 3), linearly interpolated
        between the two bracketing frames; NaN when either is missing or outside the recording."""
        idx = self.indices(names)
        pos = np.asarray(positions, dtype=float)
        lo = np.floor(pos).astype(int)
        hi = np.ceil(pos).astype(int)
        alpha = (pos - lo)[:, None, None]
        inside = (lo >= 1) & (hi <= self.n_frames)
        lo_c, hi_c = np.clip(lo, 1, self.n_frames) - 1, np.clip(hi, 1, self.n_frames) - 1
        pts = self.points[:, idx]
        out = (1 - alpha) * pts[lo_c] + alpha * pts[hi_c]
        both = np.isfinite(pts[lo_c]).all(-1) & np.isfinite(pts[hi_c]).all(-1)   # a missing bracket stays missing
        out[~(both & inside[:, None])] = np.nan
        return out

    def physical_markers_present(self, positions) -> np.ndarray:
        """(T,) the official validity check on those of the 39 physical markers this file has."""
        names = []
        for alternatives in PHYSICAL_MARKERS:
            for n in alternatives.split("|"):
                if find_label(self.labels, n) is not None:
                    names.append(n)
                    break
        if not names:
            return np.ones(len(np.atleast_1d(positions)), dtype=bool)
        return np.isfinite(self.sample(positions, names)).all(axis=(1, 2))


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def endpoints(mocap: Mocap, positions, head_length_mm=HEAD_LENGTH_MM):
    """The 20 endpoints (T, 20, 3) at the given mocap positions and the valid mask (T,); invalid -> NaN."""
    pts = mocap.sample(positions, REQUIRED_LABELS)
    p = {n: pts[:, i] for i, n in enumerate(REQUIRED_LABELS)}
    out = np.empty((len(pts), 20, 3))
    for name, label in _DIRECT.items():
        out[:, ENDPOINT_NAMES.index(name)] = p[label]
    with np.errstate(invalid="ignore", divide="ignore"):
        torso_len = np.linalg.norm(p["TRXO"] - p["PELO"], axis=-1, keepdims=True)
        out[:, ENDPOINT_NAMES.index("torsoProximal")] = p["PELO"] + torso_len * _unit(p["PELP"] - p["PELO"])
        out[:, ENDPOINT_NAMES.index("headDistal")] = p["TRXO"] + head_length_mm * _unit(p["HEDP"] - p["HEDO"])
    valid = np.isfinite(out).all(axis=(1, 2)) & mocap.physical_markers_present(positions)
    out[~valid] = np.nan
    return out, valid


def _missing_to_nan(points, extra_missing=None):
    points = np.array(points, dtype=float)
    missing = np.all(points == 0, axis=-1)
    if extra_missing is not None:
        missing |= extra_missing
    points[missing] = np.nan
    return points


def _as_list(x):
    if isinstance(x, dict):
        return [x]
    if isinstance(x, np.ndarray):
        return list(x.ravel())
    return list(x) if isinstance(x, (list, tuple)) else [x]


def _text(x):
    if isinstance(x, np.ndarray):
        x = x.ravel().tolist()
    if isinstance(x, (list, tuple)):
        return "".join(_text(v) for v in x)
    return str(x)


def _labels_from_parameter_group(path, pg):
    for group in _as_list(pg):
        if isinstance(group, dict) and "POINT" in _text(group.get("name", "")).upper():
            for par in _as_list(group.get("Parameter", [])):
                if isinstance(par, dict) and "LABELS" in _text(par.get("name", "")).upper():
                    data = par.get("data", [])
                    if isinstance(data, str):
                        return [data]
                    return [_text(d) for d in np.asarray(data, dtype=object).ravel()]
            raise FormatError(path, "ParameterGroup POINT has no LABELS parameter")
    raise FormatError(path, "ParameterGroup has no POINT group (needed for the marker labels)")


def read_mat(path) -> Mocap:
    """The HumanEva .mat cache: `Markers` frames x points x 3 (mm), labels in ParameterGroup POINT/LABELS."""
    import scipy.io
    path = Path(path)
    if not path.is_file():
        raise FormatError(path, "file not found")
    try:
        # Markers unsimplified (simplify_cells would squeeze a 1-point or 1-frame array), the structs simplified.
        raw = scipy.io.loadmat(str(path), variable_names=["Markers"])
        d = scipy.io.loadmat(str(path), simplify_cells=True, variable_names=["ParameterGroup", "VideoFrameRate"])
    except Exception as exc:  # scipy raises several types for corrupt files
        raise FormatError(path, f"not a readable MATLAB file: {exc}") from None
    d["Markers"] = raw.get("Markers")
    for key in ("Markers", "ParameterGroup"):
        if d.get(key) is None:
            raise FormatError(path, f"no '{key}' variable (a HumanEva mocap .mat has Markers and ParameterGroup)")
    markers = np.asarray(d["Markers"], dtype=float)
    if markers.ndim != 3 or markers.shape[2] != 3:
        raise FormatError(path, f"Markers: expected frames x points x 3, got shape {markers.shape}")
    labels = _labels_from_parameter_group(path, d["ParameterGroup"])
    if len(labels) < markers.shape[1]:
        raise FormatError(path, f"{markers.shape[1]} points but only {len(labels)} labels")
    rate = float(np.asarray(d.get("VideoFrameRate", 120.0)).ravel()[0])
    return Mocap(path, labels[:markers.shape[1]], _missing_to_nan(markers), rate)


def read_c3d(path) -> Mocap:
    """A .c3d file through the `c3d` package; a negative residual or an exact (0, 0, 0) point is missing."""
    import c3d
    path = Path(path)
    if not path.is_file():
        raise FormatError(path, "file not found")
    try:
        with open(path, "rb") as f, warnings.catch_warnings():
            warnings.simplefilter("ignore")     # the package warns about files without analog data
            reader = c3d.Reader(f)
            labels = [str(l).strip() for l in reader.point_labels]
            frames = [p.copy() for _, p, _ in reader.read_frames()]
            rate = float(reader.point_rate)
    except FormatError:
        raise
    except Exception as exc:
        raise FormatError(path, f"not a readable C3D file: {exc}") from None
    if not frames:
        raise FormatError(path, "no frames")
    data = np.stack(frames)                      # (F, P, 5): x y z residual camera-mask
    return Mocap(path, labels, _missing_to_nan(data[:, :, :3], data[:, :, 3] < 0), rate)


def read_mocap(path) -> Mocap:
    suffix = Path(path).suffix.lower()
    if suffix == ".mat":
        return read_mat(path)
    if suffix == ".c3d":
        return read_c3d(path)
    raise FormatError(path, "unknown mocap format (expected .mat or .c3d)")


def write_mat(path, labels, points, rate=120.0) -> None:
    """Write points (F, P, 3) mm in the HumanEva .mat layout; NaN (missing) is stored as (0, 0, 0)."""
    import scipy.io
    points = np.nan_to_num(np.asarray(points, dtype=float), nan=0.0)
    par = np.empty((1, 2), dtype=[("name", "O"), ("data", "O")])
    par[0, 0] = (np.array(["USED"], dtype=object), np.array([[float(len(labels))]]))
    par[0, 1] = (np.array(["LABELS"], dtype=object), np.array([list(labels)], dtype=object))
    pg = np.empty((1, 1), dtype=[("name", "O"), ("Parameter", "O")])
    pg[0, 0] = (np.array(["POINT"], dtype=object), par)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    scipy.io.savemat(str(path), {"Markers": points, "ParameterGroup": pg, "VideoFrameRate": float(rate)})


def write_c3d(path, labels, points, rate=120.0) -> None:
    """Write points (F, P, 3) mm as .c3d (float storage); NaN (missing) gets residual -1 and (0, 0, 0)."""
    import c3d
    points = np.asarray(points, dtype=float)
    writer = c3d.Writer(point_rate=float(rate))
    frames = []
    for frame in points:
        p = np.zeros((len(frame), 5), dtype=np.float32)
        missing = ~np.isfinite(frame).all(axis=1)
        p[:, :3] = np.where(missing[:, None], 0.0, frame)
        p[missing, 3] = -1
        frames.append((p, np.empty((0, 0), dtype=np.float32)))
    writer.add_frames(frames)
    writer.set_point_labels(list(labels))
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        writer.write(f)
