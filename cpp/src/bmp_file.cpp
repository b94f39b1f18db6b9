// The BMP reader of bmp_file.hpp: one read() of the whole file, the header checked, then each stored row
// (bottom-up unless the height is negative) converted into its row of the caller's buffer.
#include "swarmtrack/bmp_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

namespace swarmtrack {
namespace {

constexpr std::size_t kFileHeader = 14, kInfoHeader = 40;

std::uint16_t u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | p[1] << 8); }
std::uint32_t u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}
std::int32_t i32(const std::uint8_t* p) { return static_cast<std::int32_t>(u32(p)); }

// OpenCV's fixed-point BGR to grey (icvCvt_BGR2Gray_8u_C3C1R), which its BMP decoder applies to palette
// entries and 24-bit pixels alike.
inline std::uint8_t grey_of(std::uint32_t b, std::uint32_t g, std::uint32_t r) {
  return static_cast<std::uint8_t>((1868 * b + 9617 * g + 4899 * r + 8192) >> 14);
}

// The calling thread's file buffer: grown to the largest file read, never shrunk. Not a std::vector, whose
// resize would zero the bytes that read() is about to overwrite.
struct FileBuffer {
  std::unique_ptr<std::uint8_t[]> bytes;
  std::size_t capacity = 0;
};

// The whole regular file at path into the thread's buffer; its data and size, or nullptr.
const std::uint8_t* read_file(const std::string& path, std::size_t& size) {
  thread_local FileBuffer buffer;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return nullptr;
  struct stat st;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || st.st_size < 0) {
    ::close(fd);
    return nullptr;
  }
  const auto want = static_cast<std::size_t>(st.st_size);
  if (want > buffer.capacity) {
    buffer.bytes.reset(new std::uint8_t[want]);
    buffer.capacity = want;
  }
  std::size_t got = 0;
  while (got < want) {
    const ssize_t n = ::read(fd, buffer.bytes.get() + got, want - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // a file that shrank since fstat: what was read is checked like a short file
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  size = got;
  return buffer.bytes.get();
}

// Row kernels; t is the threshold (-1: none). Plain loops with constant work per byte, which the compiler
// vectorises at the build's base level.
void copy_row(const std::uint8_t* src, int w, std::uint8_t* dst) { std::memcpy(dst, src, static_cast<std::size_t>(w)); }

void threshold_row(const std::uint8_t* __restrict src, int w, std::uint8_t t, std::uint8_t* __restrict dst) {
  for (int x = 0; x < w; ++x) dst[x] = src[x] > t ? 255 : 0;
}

void lookup_row(const std::uint8_t* __restrict src, int w, const std::uint8_t* __restrict lut,
                std::uint8_t* __restrict dst) {
  for (int x = 0; x < w; ++x) dst[x] = lut[src[x]];
}

void bgr_row(const std::uint8_t* __restrict src, int w, int t, std::uint8_t* __restrict dst) {
  for (int x = 0; x < w; ++x) {
    const std::uint8_t v = grey_of(src[3 * x], src[3 * x + 1], src[3 * x + 2]);
    dst[x] = t < 0 ? v : v > t ? 255 : 0;
  }
}

}  // namespace

const char* to_string(BmpRead r) {
  switch (r) {
    case BmpRead::taken: return "taken";
    case BmpRead::unreadable: return "unreadable";
    case BmpRead::other_layout: return "another BMP layout";
    case BmpRead::other_size: return "another size";
    case BmpRead::truncated: return "truncated";
  }
  return "?";
}

BmpRead read_grey_bmp(const std::string& path, int width, int height, int threshold, std::uint8_t* out) {
  if (width <= 0 || height <= 0 || threshold < -1 || threshold > 255) return BmpRead::other_size;
  std::size_t size = 0;
  const std::uint8_t* f = read_file(path, size);
  if (!f) return BmpRead::unreadable;
  if (size < kFileHeader + kInfoHeader || f[0] != 'B' || f[1] != 'M') return BmpRead::other_layout;
  const std::uint32_t offset = u32(f + 10), header = u32(f + 14), compression = u32(f + 30), colours = u32(f + 46);
  const std::int32_t w = i32(f + 18), h = i32(f + 22);
  const int planes = u16(f + 26), bits = u16(f + 28);
  if (header != kInfoHeader || planes != 1 || (bits != 8 && bits != 24) || compression != 0 || w <= 0 || h == 0 ||
      h == INT32_MIN)
    return BmpRead::other_layout;
  const std::size_t palette_at = kFileHeader + kInfoHeader;
  const std::size_t entries = bits == 8 ? (colours == 0 ? 256 : colours) : 0;
  if (entries > 256 || offset < palette_at + 4 * entries) return BmpRead::other_layout;
  if (w != width || std::abs(h) != height) return BmpRead::other_size;
  const std::size_t stride = (static_cast<std::size_t>(w) * (bits / 8) + 3) / 4 * 4;
  if (offset + stride * static_cast<std::size_t>(height) > size) return BmpRead::truncated;
  const bool bottom_up = h > 0;
  auto row = [&](int y) {
    return f + offset + stride * static_cast<std::size_t>(bottom_up ? height - 1 - y : y);
  };
  auto dst = [&](int y) { return out + static_cast<std::size_t>(y) * width; };
  if (bits == 24) {
    for (int y = 0; y < height; ++y) bgr_row(row(y), width, threshold, dst(y));
    return BmpRead::taken;
  }
  // 8 bits: the palette as grey levels (entries the file does not hold are black, as OpenCV reads them),
  // then the threshold folded in.
  std::uint8_t lut[256] = {};
  bool ramp = true;
  for (std::size_t i = 0; i < 256; ++i) {
    if (i < entries) {
      const std::uint8_t* e = f + palette_at + 4 * i;
      lut[i] = grey_of(e[0], e[1], e[2]);
    }
    ramp = ramp && lut[i] == i;
  }
  if (ramp && threshold < 0) {
    for (int y = 0; y < height; ++y) copy_row(row(y), width, dst(y));
  } else if (ramp) {
    for (int y = 0; y < height; ++y) threshold_row(row(y), width, static_cast<std::uint8_t>(threshold), dst(y));
  } else {
    if (threshold >= 0)
      for (auto& v : lut) v = v > threshold ? 255 : 0;
    for (int y = 0; y < height; ++y) lookup_row(row(y), width, lut, dst(y));
  }
  return BmpRead::taken;
}

}  // namespace swarmtrack
