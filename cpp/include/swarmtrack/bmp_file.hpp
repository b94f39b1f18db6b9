// BMP frames read as grey straight into a caller's buffer: the tracking loop's fast path for the
// Brown/PARSEC layout (8-bit frames and masks). It takes uncompressed 8-bit files with any palette and
// uncompressed 24-bit files (BITMAPINFOHEADER, bottom-up or top-down rows) and gives the values of
// OpenCV's imread(IMREAD_GRAYSCALE): a palette entry or pixel (B, G, R) is (1868 B + 9617 G + 4899 R +
// 2^13) >> 14, which is the index itself for the grey-ramp palette. Every other file (another depth,
// compression or header, a truncated one, a missing one, another size) is left to the caller's general
// reader (Python's datasets/bmp.py over OpenCV), which also says what is wrong with it.
#pragma once

#include <cstdint>
#include <string>

namespace swarmtrack {

// What read_grey_bmp did with a file.
enum class BmpRead {
  taken,         // out holds the image
  unreadable,    // missing, not a regular file, or a read error
  other_layout,  // not an uncompressed 8-bit or 24-bit BMP with a BITMAPINFOHEADER (or inconsistent)
  other_size,    // a BMP of another width or height than asked for
  truncated,     // shorter than its pixel rows
};
const char* to_string(BmpRead r);

// Reads the BMP at path, which must be width x height, into out (height rows of width bytes, top row
// first). threshold in 0..255: out is 255 where the grey value exceeds it and 0 elsewhere (a foreground
// mask); -1: the grey values. Unless the result is taken, out is unspecified. The file is read with
// one read() into a buffer of the calling thread's (kept: fresh pages cost more than the read).
BmpRead read_grey_bmp(const std::string& path, int width, int height, int threshold, std::uint8_t* out);

}  // namespace swarmtrack
