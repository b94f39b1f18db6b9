"""8-bit greyscale BMP files, byte-exact to the layout the Brown/PARSEC readers expect.

Layout written: BITMAPFILEHEADER (14 bytes), BITMAPINFOHEADER (40 bytes), a 256-entry greyscale palette
(B, G, R, 0) = (i, i, i, 0), then the pixels bottom-up, each row padded with zeros to a multiple of 4 bytes.
biClrUsed is 256, because readers of this layout skip exactly biClrUsed palette entries; biCompression is
BI_RGB (0), biSizeImage is the padded pixel size, the resolution fields are 0 and biClrImportant is 0 (all).
Reading goes through OpenCV, which accepts every valid BMP.
"""
from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from swarmtrack.errors import FormatError
from swarmtrack.textfiles import write_atomically

FILE_HEADER_SIZE = 14
INFO_HEADER_SIZE = 40
PALETTE_ENTRIES = 256
PIXEL_OFFSET = FILE_HEADER_SIZE + INFO_HEADER_SIZE + 4 * PALETTE_ENTRIES  # 1078

_PALETTE = np.repeat(np.arange(256, dtype=np.uint8), 4).reshape(256, 4)
_PALETTE[:, 3] = 0
_PALETTE = _PALETTE.tobytes()


def row_stride(width: int) -> int:
    """Bytes per stored row: width rounded up to a multiple of 4."""
    return (width + 3) // 4 * 4


def bmp_header(width: int, height: int) -> bytes:
    """The 1078 bytes before the pixels of a width x height 8-bit greyscale BMP."""
    if width <= 0 or height <= 0:
        raise ValueError(f"BMP size must be positive, got {width} x {height}")
    image_size = row_stride(width) * height
    file_header = struct.pack("<2sIHHI", b"BM", PIXEL_OFFSET + image_size, 0, 0, PIXEL_OFFSET)
    info_header = struct.pack("<IiiHHIIiiII", INFO_HEADER_SIZE, width, height, 1, 8, 0, image_size, 0, 0,
                              PALETTE_ENTRIES, 0)
    return file_header + info_header + _PALETTE


def encode_grey_bmp(image) -> bytes:
    """A (H, W) uint8 image as the bytes of an 8-bit greyscale BMP."""
    image = np.asarray(image)
    if image.ndim != 2 or image.dtype != np.uint8:
        raise ValueError(f"greyscale BMP: expected a (H, W) uint8 image, got {image.dtype} {image.shape}")
    h, w = image.shape
    rows = np.zeros((h, row_stride(w)), dtype=np.uint8)
    rows[:, :w] = image[::-1]  # bottom-up
    return bmp_header(w, h) + rows.tobytes()


def write_grey_bmp(path, image) -> None:
    """Write a (H, W) uint8 image as an 8-bit greyscale BMP, atomically (readers never see half a file)."""
    write_atomically(path, encode_grey_bmp(image))


def read_bmp(path, grey=True) -> np.ndarray:
    """Read a BMP (any depth) as uint8: (H, W) when grey, else (H, W) or (H, W, 3) RGB as stored."""
    import cv2
    path = Path(path)
    if not path.is_file():
        raise FormatError(path, "file not found")
    img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE if grey else cv2.IMREAD_UNCHANGED)
    if img is None:
        raise FormatError(path, "not a readable image")
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGRA2RGB if img.shape[2] == 4 else cv2.COLOR_BGR2RGB)
    return img
