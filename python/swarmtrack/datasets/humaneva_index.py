"""What a HumanEva-I/II root holds: subjects, actions, trials, cameras, and the official partitions.

Layout (folder-name case varies between copies, so every name is matched case-insensitively):
```
<root>/S1/Calibration_Data/C1.cal ... BW4.cal
<root>/S1/Image_Data/Walking_1_(C1).avi        or a folder Walking_1_(C1)/ of numbered images (HumanEva-II)
<root>/S1/Mocap_Data/Walking_1.mat, Walking_1.c3d
<root>/S1/Sync_Data/Walking_1_(C1).ofs
<root>/Background/Background_1_(C1).avi        (or a folder; also accepted under <root>/S1/)
```
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

# Camera order of the official code: HumanEva-I C1-C3 then BW1-BW4; HumanEva-II C1-C4.
CAMERA_ORDER = ("C1", "C2", "C3", "C4", "BW1", "BW2", "BW3", "BW4")

# The official partitions (he_dataset.m): (dataset, subject, action, trial, first frame, last frame, partition).
_I = "HumanEvaI"
PARTITIONS = [
    (_I, "S1", "Walking", 1, 6, 590, "Validate"), (_I, "S1", "Walking", 1, 591, 1203, "Train"),
    (_I, "S1", "Walking", 2, 6, 1004, "Test"), (_I, "S1", "Walking", 3, 1, 3238, "Train"),
    (_I, "S1", "Jog", 1, 6, 367, "Validate"), (_I, "S1", "Jog", 1, 368, 740, "Train"),
    (_I, "S1", "Jog", 2, 6, 874, "Test"), (_I, "S1", "Jog", 3, 1, 3175, "Train"),
    (_I, "S1", "ThrowCatch", 1, 6, 473, "Validate"), (_I, "S1", "ThrowCatch", 1, 474, 945, "Train"),
    (_I, "S1", "ThrowCatch", 2, 6, 951, "Test"), (_I, "S1", "ThrowCatch", 3, 1, 3453, "Train"),
    (_I, "S1", "Gestures", 1, 6, 395, "Validate"), (_I, "S1", "Gestures", 1, 396, 801, "Train"),
    (_I, "S1", "Gestures", 2, 6, 1070, "Test"), (_I, "S1", "Gestures", 3, 1, 2127, "Train"),
    (_I, "S1", "Box", 1, 6, 385, "Validate"), (_I, "S1", "Box", 1, 386, 789, "Train"),
    (_I, "S1", "Box", 2, 6, 606, "Test"), (_I, "S1", "Box", 3, 1, 1653, "Train"),
    (_I, "S1", "Combo", 2, 6, 2602, "Test"),
    (_I, "S2", "Walking", 1, 6, 438, "Validate"), (_I, "S2", "Walking", 1, 439, 876, "Train"),
    (_I, "S2", "Walking", 2, 6, 1093, "Test"), (_I, "S2", "Walking", 3, 1, 1523, "Train"),
    (_I, "S2", "Jog", 1, 6, 398, "Validate"), (_I, "S2", "Jog", 1, 399, 795, "Train"),
    (_I, "S2", "Jog", 2, 6, 727, "Test"), (_I, "S2", "Jog", 3, 1, 1573, "Train"),
    (_I, "S2", "ThrowCatch", 1, 6, 550, "Validate"), (_I, "S2", "ThrowCatch", 1, 551, 1128, "Train"),
    (_I, "S2", "ThrowCatch", 2, 6, 1399, "Test"), (_I, "S2", "ThrowCatch", 3, 1, 3340, "Train"),
    (_I, "S2", "Gestures", 1, 6, 500, "Validate"), (_I, "S2", "Gestures", 1, 501, 901, "Train"),
    (_I, "S2", "Gestures", 2, 6, 1062, "Test"), (_I, "S2", "Gestures", 3, 1, 3551, "Train"),
    (_I, "S2", "Box", 1, 6, 382, "Validate"), (_I, "S2", "Box", 1, 383, 734, "Train"),
    (_I, "S2", "Box", 2, 6, 989, "Test"), (_I, "S2", "Box", 3, 1, 3108, "Train"),
    (_I, "S2", "Combo", 2, 6, 2054, "Test"),
    (_I, "S3", "Walking", 1, 6, 448, "Validate"), (_I, "S3", "Walking", 1, 449, 939, "Train"),
    (_I, "S3", "Walking", 2, 6, 805, "Test"), (_I, "S3", "Walking", 3, 1, 2358, "Train"),
    (_I, "S3", "Jog", 1, 6, 401, "Validate"), (_I, "S3", "Jog", 1, 402, 842, "Train"),
    (_I, "S3", "Jog", 2, 6, 864, "Test"), (_I, "S3", "Jog", 3, 1, 1973, "Train"),
    (_I, "S3", "ThrowCatch", 1, 6, 493, "Validate"), (_I, "S3", "ThrowCatch", 1, 494, 1027, "Train"),
    (_I, "S3", "ThrowCatch", 2, 6, 1000, "Test"), (_I, "S3", "ThrowCatch", 3, 1, 2074, "Train"),
    (_I, "S3", "Gestures", 1, 6, 533, "Validate"), (_I, "S3", "Gestures", 1, 534, 1102, "Train"),
    (_I, "S3", "Gestures", 2, 6, 553, "Test"), (_I, "S3", "Gestures", 3, 1, 1789, "Train"),
    (_I, "S3", "Box", 1, 6, 512, "Validate"), (_I, "S3", "Box", 1, 513, 1021, "Train"),
    (_I, "S3", "Box", 2, 6, 753, "Test"), (_I, "S3", "Box", 3, 1, 1573, "Train"),
    (_I, "S3", "Combo", 2, 6, 1798, "Test"),
    (_I, "S4", "Walking", 2, 6, 667, "Test"), (_I, "S4", "Jog", 2, 6, 590, "Test"),
    (_I, "S4", "ThrowCatch", 2, 6, 773, "Test"), (_I, "S4", "Gestures", 2, 6, 459, "Test"),
    (_I, "S4", "Box", 2, 6, 574, "Test"), (_I, "S4", "Combo", 2, 6, 1102, "Test"),
    ("HumanEvaII", "S2", "Combo", 1, 1, 1202, "Test"), ("HumanEvaII", "S4", "Combo", 4, 2, 1258, "Test"),
]
PARTITION_NAMES = ("Train", "Validate", "Test")
FIRST_USABLE_FRAME = 6   # frames 1-5 are unusable (a codec bug); every official range of trials 1-2 starts at 6

_VIDEO_RE = re.compile(r"^(?P<action>[A-Za-z]+)_(?P<trial>\d+)_\((?P<camera>[A-Za-z]+\d+)\)(?P<ext>\.avi)?$",
                       re.IGNORECASE)


def child(folder: Path, name: str):
    """folder/name matched case-insensitively; None when absent."""
    exact = folder / name
    if exact.exists():
        return exact
    if folder.is_dir():
        low = name.lower()
        for p in folder.iterdir():
            if p.name.lower() == low:
                return p
    return None


def canonical_camera(name: str) -> str:
    return name.upper()


def camera_sort_key(name: str):
    n = canonical_camera(name)
    return (CAMERA_ORDER.index(n), n) if n in CAMERA_ORDER else (len(CAMERA_ORDER), n)


def partitions(partition=None, subject=None, action=None, trial=None):
    """The official partition rows matching the given fields (case-insensitive names)."""
    out = []
    for row in PARTITIONS:
        _, s, a, tr, _, _, part = row
        if ((partition is None or part.lower() == partition.lower()) and
                (subject is None or s.lower() == subject.lower()) and
                (action is None or a.lower() == action.lower()) and (trial is None or tr == int(trial))):
            out.append(row)
    return out


@dataclass
class Trial:
    """One recording: subject, action, trial, and the cameras found for it (video or image folder)."""
    subject: str
    action: str
    trial: int
    videos: dict = field(default_factory=dict)       # camera -> path (.avi or folder)

    @property
    def cameras(self):
        return sorted(self.videos, key=camera_sort_key)


def subjects(root) -> list:
    root = Path(root)
    return sorted(p.name for p in root.iterdir() if p.is_dir() and re.fullmatch(r"S\d+", p.name, re.IGNORECASE)
                  and child(p, "Image_Data") is not None)


def trials(root, subject=None) -> list:
    """Every (subject, action, trial) with at least one video or image folder, cameras attached."""
    root = Path(root)
    found = {}
    for s in subjects(root) if subject is None else [subject]:
        sdir = child(root, s)
        images = child(sdir, "Image_Data") if sdir is not None else None
        if images is None:
            continue
        for p in images.iterdir():
            m = _VIDEO_RE.match(p.name)
            if m and (p.is_dir() or m.group("ext")):
                key = (sdir.name, m.group("action"), int(m.group("trial")))
                found.setdefault(key, Trial(*key)).videos[canonical_camera(m.group("camera"))] = p
    return [found[k] for k in sorted(found, key=lambda k: (k[0].upper(), k[1].lower(), k[2]))]


def detect(root) -> bool:
    root = Path(root)
    return root.is_dir() and bool(subjects(root))
