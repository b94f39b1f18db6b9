"""8-bit greyscale BMP files, byte-exact to the layout the Brown/PARSEC readers expect.

Layout written: BITMAPFILEHEADER (14 bytes), BITMAPINFOHEADER (40 bytes), a 256-entry greyscale palette
(B, G, R, 0) = (i, i, i, 0), then the pixels bottom-up, each row padded with zeros to a multiple of 4 bytes.
biClrUsed is 256, because readers of this layout skip exactly biClrUsed palette entries; biCompression is
BI_RGB (0), biSizeImage is the padded pixel size, the resolution fields are 0 and biClrImportant is 0 (all).
Reading goes through OpenCV, which accepts every valid BMP; `GreyBmpReader` reads this one layout (what the
Brown/PARSEC frames and masks are) into buffers it is given, and leaves every other BMP to OpenCV.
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


def _grey_ramp(palette) -> bool:
    """The 256 entries are (i, i, i, any): OpenCV ignores the fourth byte, which some writers fill."""
    if palette == _PALETTE:
        return True
    entries = np.frombuffer(palette, np.uint8).reshape(PALETTE_ENTRIES, 4)
    return bool(np.array_equal(entries[:, :3], _RAMP))


_RAMP = np.repeat(np.arange(256, dtype=np.uint8)[:, None], 3, axis=1)


class GreyBmpReader:
    """Reads greyscale BMP frames into caller-owned arrays, the same values as `read_bmp(path)`.

    A tracking loop reads eight 644x488 files a frame. OpenCV decodes an 8-bit BMP row by row through its
    palette and returns a fresh array, and thresholding a mask with NumPy makes int64 temporaries; on this
    project's virtual machine the fresh pages alone cost more than the tracker's frame. So the file is read
    into one reused byte buffer and flipped into `out` by OpenCV (bottom-up rows; no allocation). Only an
    uncompressed 8-bit file whose 256-entry palette is the grey ramp (i, i, i) takes this path: there a
    pixel's grey value is its index, exactly what OpenCV's grey conversion of the palette gives. Any other
    BMP (colour, compressed, another palette) goes through `read_bmp` and is copied into `out`.
    One reader per thread: the byte buffer is its own.
    """

    def __init__(self):
        self._buffer = bytearray(PIXEL_OFFSET + 4 * 1024 * 1024)

    def _pixels(self, path):
        """(H, W) view of the stored rows (bottom-up) of a ramp-palette 8-bit BMP, or None for any other file."""
        try:
            with open(path, "rb", buffering=0) as f:
                size = f.readinto(self._buffer)
                if size == len(self._buffer) and f.read(1):
                    return None                     # larger than the buffer: leave it to OpenCV
        except OSError:
            return None                             # read_bmp says what is wrong with the path
        buf = self._buffer
        if size < PIXEL_OFFSET or buf[0:2] != b"BM":
            return None
        offset, = struct.unpack_from("<I", buf, 10)
        header, width, height, planes, bits, compression = struct.unpack_from("<IiiHHI", buf, 14)
        colours, = struct.unpack_from("<I", buf, 46)
        if (header != INFO_HEADER_SIZE or planes != 1 or bits != 8 or compression != 0 or width <= 0
                or height == 0 or colours not in (0, PALETTE_ENTRIES) or offset < PIXEL_OFFSET
                or not _grey_ramp(buf[FILE_HEADER_SIZE + INFO_HEADER_SIZE:PIXEL_OFFSET])):
            return None
        h, stride = abs(height), row_stride(width)
        if offset + stride * h > size:
            return None                             # truncated: read_bmp reports it
        rows = np.frombuffer(buf, np.uint8, stride * h, offset).reshape(h, stride)[:, :width]
        return rows, height > 0

    def read(self, path, out=None, threshold=None, size_rule=None) -> np.ndarray:
        """The (H, W) uint8 grey image of the BMP at path, written into out when given (a C-contiguous
        (H, W) uint8 array; a file of another size is a FormatError, "image is W x H, <size_rule> w x h").
        threshold: t gives 255 where the value exceeds t and 0 elsewhere (a foreground mask)."""
        import cv2
        found = self._pixels(path)
        if found is None:
            img = read_bmp(path)
            shape = img.shape
        else:
            rows, bottom_up = found
            shape = rows.shape
        if out is None:
            out = np.empty(shape, np.uint8)
        elif out.shape != shape:
            raise FormatError(path, f"image is {shape[1]} x {shape[0]}, {size_rule or 'expected'} "
                                    f"{out.shape[1]} x {out.shape[0]}")
        elif out.dtype != np.uint8 or not out.flags.c_contiguous:
            raise ValueError("out: expected a C-contiguous uint8 array")
        if found is None:
            out[...] = img
        elif bottom_up:
            cv2.flip(rows, 0, dst=out)
        else:
            out[...] = rows
        if threshold is not None:
            cv2.threshold(out, threshold, 255, cv2.THRESH_BINARY, dst=out)
        return out
