"""Frame sources: video files through OpenCV (HumanEva AVIs, Pose2Sim MP4s) and folders of numbered images.

Frames are addressed 0-based here (video frame v of the official 1-based code is index v - 1) and come back
as uint8 RGB (H, W, 3), or (H, W) grey for greyscale cameras. A frame that cannot be read (missing file,
truncated video) raises FormatError naming the file.
"""
from __future__ import annotations

import re
import threading
from pathlib import Path

import numpy as np

from swarmtrack.errors import FormatError

IMAGE_SUFFIXES = (".bmp", ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".pgm", ".ppm")
_NUMBERED = re.compile(r"^(?P<stem>.*?)(?P<num>\d+)$")


def _convert(bgr, grey):
    import cv2
    if bgr.ndim == 2:
        return bgr if grey else cv2.cvtColor(bgr, cv2.COLOR_GRAY2RGB)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY if grey else cv2.COLOR_BGR2RGB)


class VideoFile:
    """A video file read with OpenCV, one frame at a time; sequential reads are fast, other reads seek."""

    def __init__(self, path, grey=False):
        import cv2
        self.path = Path(path)
        self.grey = grey
        if not self.path.is_file():
            raise FormatError(self.path, "file not found")
        cap = cv2.VideoCapture(str(self.path))
        if not cap.isOpened():
            raise FormatError(self.path, "not a readable video")
        self.n_frames = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        self.width = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        self.height = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        self.fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)   # 0 when the container does not say
        self._cap, self._next = cap, 0
        self._lock = threading.Lock()     # one capture object: serialise readers

    def frame(self, index: int) -> np.ndarray:
        import cv2
        with self._lock:
            if index < 0:
                raise FormatError(self.path, f"frame {index + 1} does not exist (frames are numbered from 1)")
            if index != self._next:
                self._cap.set(cv2.CAP_PROP_POS_FRAMES, index)
            ok, img = self._cap.read()
            self._next = index + 1 if ok else -1
        if not ok or img is None:
            raise FormatError(self.path, f"cannot read video frame {index + 1} (the header says {self.n_frames} "
                                         "frames; the file may be truncated)")
        return _convert(img, self.grey)

    @property
    def next_index(self) -> int:
        """The frame a sequential read returns next (-1 after a failed read)."""
        return self._next

    def check_readable(self, last_index: int) -> None:
        """Raise unless frames up to last_index exist and the last one decodes (catches truncated files)."""
        if last_index >= self.n_frames:
            raise FormatError(self.path, f"video has {self.n_frames} frames, frame {last_index + 1} is needed")
        self.frame(last_index)


class ImageFolder:
    """A folder of numbered images, video frame 1 being the lowest number (image_stream.m)."""

    def __init__(self, path, grey=False):
        self.path = Path(path)
        self.grey = grey
        files = {}
        if self.path.is_dir():
            for p in self.path.iterdir():
                m = _NUMBERED.match(p.stem)
                if p.suffix.lower() in IMAGE_SUFFIXES and m:
                    files.setdefault(int(m.group("num")), p)
        if not files:
            raise FormatError(self.path, "no numbered images (.bmp, .png, .jpg, .tif) in this folder")
        self._files = files
        self.first = min(files)
        self.n_frames = max(files) - self.first + 1
        h, w = self._read(self.first).shape[:2]
        self.width, self.height = w, h
        sample = files[self.first]
        m = _NUMBERED.match(sample.stem)
        self._pattern = (m.group("stem"), len(m.group("num")), sample.suffix)

    def _expected_name(self, number):
        stem, digits, suffix = self._pattern
        return self.path / f"{stem}{number:0{digits}d}{suffix}"

    def _read(self, number):
        import cv2
        p = self._files.get(number)
        if p is None:
            raise FormatError(self._expected_name(number), "file not found (image missing from the folder)")
        img = cv2.imread(str(p), cv2.IMREAD_COLOR)
        if img is None:
            raise FormatError(p, "not a readable image")
        return img

    def frame(self, index: int) -> np.ndarray:
        return _convert(self._read(self.first + index), self.grey)

    def check_readable(self, last_index: int) -> None:
        self.frame(last_index)


def open_frames(path, grey=False):
    """A VideoFile for a file, an ImageFolder for a folder."""
    path = Path(path)
    return ImageFolder(path, grey) if path.is_dir() else VideoFile(path, grey)
