// The core's frame path: read_grey_bmp on the layouts it takes and the files it leaves to the general
// reader, and FrameReader's frames (in order, the maps of extract_files, refused frames, the stepped()
// rule, closing early). The threaded part also runs under TSan.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "swarmtrack/bmp_file.hpp"
#include "swarmtrack/features.hpp"
#include "swarmtrack/frame_reader.hpp"

using namespace swarmtrack;
namespace fs = std::filesystem;

namespace {

void put32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// An uncompressed BMP of a (h, w) grey image: 8 bits with the grey-ramp palette, or 24 bits (B = G = R
// = the grey value, so OpenCV's grey conversion gives it back); rows bottom-up unless top_down.
std::vector<std::uint8_t> bmp_bytes(const std::vector<std::uint8_t>& img, int w, int h, int bits = 8,
                                    bool top_down = false) {
  const std::size_t palette = bits == 8 ? 1024 : 0, stride = (static_cast<std::size_t>(w) * (bits / 8) + 3) / 4 * 4;
  const std::size_t offset = 54 + palette, size = offset + stride * h;
  std::vector<std::uint8_t> b(size, 0);
  b[0] = 'B', b[1] = 'M';
  put32(b, 2, static_cast<std::uint32_t>(size));
  put32(b, 10, static_cast<std::uint32_t>(offset));
  put32(b, 14, 40);
  put32(b, 18, static_cast<std::uint32_t>(w));
  put32(b, 22, static_cast<std::uint32_t>(top_down ? -h : h));
  b[26] = 1, b[28] = static_cast<std::uint8_t>(bits);
  put32(b, 34, static_cast<std::uint32_t>(stride * h));
  if (bits == 8) {
    put32(b, 46, 256);
    for (int i = 0; i < 256; ++i) b[54 + 4 * i] = b[55 + 4 * i] = b[56 + 4 * i] = static_cast<std::uint8_t>(i);
  }
  for (int y = 0; y < h; ++y) {
    std::uint8_t* row = b.data() + offset + stride * (top_down ? y : h - 1 - y);
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < bits / 8; ++k) row[x * (bits / 8) + k] = img[static_cast<std::size_t>(y) * w + x];
  }
  return b;
}

void write(const fs::path& p, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("swarmtrack-frames-" + std::to_string(::getpid()) + "-" +
                                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

std::vector<std::uint8_t> random_image(int w, int h, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> img(static_cast<std::size_t>(w) * h);
  for (auto& v : img) v = static_cast<std::uint8_t>(rng() % 256);
  return img;
}

}  // namespace

TEST(BmpFile, ReadsTheLayoutsItTakes) {
  TempDir dir;
  const int w = 37, h = 22;  // 8-bit rows padded to 40 bytes, 24-bit ones to 112
  const auto img = random_image(w, h, 1);
  std::vector<std::uint8_t> out(img.size());
  for (int bits : {8, 24})
    for (bool top_down : {false, true}) {
      const fs::path p = dir.path / "a.bmp";
      write(p, bmp_bytes(img, w, h, bits, top_down));
      ASSERT_EQ(read_grey_bmp(p.string(), w, h, -1, out.data()), BmpRead::taken);
      EXPECT_EQ(out, img) << bits << " bits, top-down " << top_down;
      ASSERT_EQ(read_grey_bmp(p.string(), w, h, 127, out.data()), BmpRead::taken);
      for (std::size_t i = 0; i < img.size(); ++i) ASSERT_EQ(out[i], img[i] > 127 ? 255 : 0) << i;
    }
}

TEST(BmpFile, LeavesOtherFilesToTheGeneralReader) {
  TempDir dir;
  const int w = 37, h = 22;
  const auto bytes = bmp_bytes(random_image(w, h, 2), w, h);
  std::vector<std::uint8_t> out(static_cast<std::size_t>(w + 1) * (h + 1));
  const fs::path p = dir.path / "a.bmp";
  write(p, bytes);
  EXPECT_EQ(read_grey_bmp(p.string(), w - 1, h, -1, out.data()), BmpRead::other_size);
  EXPECT_EQ(read_grey_bmp(p.string(), w, h + 1, -1, out.data()), BmpRead::other_size);
  EXPECT_EQ(read_grey_bmp((dir.path / "missing.bmp").string(), w, h, -1, out.data()), BmpRead::unreadable);
  EXPECT_EQ(read_grey_bmp(dir.path.string(), w, h, -1, out.data()), BmpRead::unreadable);
  write(p, std::vector<std::uint8_t>(bytes.begin(), bytes.end() - 1));
  EXPECT_EQ(read_grey_bmp(p.string(), w, h, -1, out.data()), BmpRead::truncated);
  auto rle = bytes;
  rle[30] = 1;  // BI_RLE8
  write(p, rle);
  EXPECT_EQ(read_grey_bmp(p.string(), w, h, -1, out.data()), BmpRead::other_layout);
  write(p, std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + 30));
  EXPECT_EQ(read_grey_bmp(p.string(), w, h, -1, out.data()), BmpRead::other_layout);
}

TEST(FrameReader, GivesTheFramesOfExtractFilesInOrder) {
  TempDir dir;
  const std::vector<std::pair<int, int>> sizes = {{37, 22}, {64, 48}};
  const int C = 2, T = 5;
  std::vector<std::vector<FrameFiles>> frames(T, std::vector<FrameFiles>(C));
  for (int t = 0; t < T; ++t)
    for (int c = 0; c < C; ++c) {
      const auto [w, h] = sizes[c];
      FrameFiles& f = frames[t][c];
      f.image = (dir.path / ("i" + std::to_string(t) + "_" + std::to_string(c) + ".bmp")).string();
      f.mask = (dir.path / ("m" + std::to_string(t) + "_" + std::to_string(c) + ".bmp")).string();
      f.width = w, f.height = h;
      write(f.image, bmp_bytes(random_image(w, h, 10 * t + c), w, h, t % 2 ? 24 : 8));
      write(f.mask, bmp_bytes(random_image(w, h, 100 + 10 * t + c), w, h));
    }
  fs::remove(frames[3][1].mask);  // frame 3 is refused: camera 1's mask is missing
  FeatureExtractor fx(C, FeatureOptions(), 2);
  std::vector<Observation> expected(T);
  for (int t = 0; t < T; ++t) EXPECT_EQ(fx.extract_files(frames[t], 127, expected[t]), t == 3 ? 1 : -1);

  FrameReader reader(fx, frames, 127);
  EXPECT_EQ(reader.frames(), static_cast<std::size_t>(T));
  std::shared_ptr<Observation> previous;
  for (int t = 0; t < T; ++t) {
    FrameReader::Frame f = reader.next();
    EXPECT_THROW(reader.next(), std::logic_error);  // stepped() first
    if (t == 3) {
      EXPECT_EQ(f.refused_camera, 1);
      EXPECT_EQ(f.why, BmpRead::unreadable);
    } else {
      ASSERT_EQ(f.refused_camera, -1) << t;
      for (int c = 0; c < C; ++c) {
        EXPECT_EQ(f.observation->cameras[c].edge, expected[t].cameras[c].edge) << t << " " << c;
        EXPECT_EQ(f.observation->cameras[c].silhouette, expected[t].cameras[c].silhouette) << t << " " << c;
      }
    }
    EXPECT_NE(f.observation, previous);  // two observations alternate
    previous = f.observation;
    reader.stepped();
  }
  EXPECT_THROW(reader.next(), std::logic_error);  // all out
}

TEST(FrameReader, ClosesEarly) {
  TempDir dir;
  std::vector<std::vector<FrameFiles>> frames(3, std::vector<FrameFiles>(1));
  for (int t = 0; t < 3; ++t) {
    frames[t][0] = {(dir.path / ("i" + std::to_string(t) + ".bmp")).string(), "", 16, 8};
    write(frames[t][0].image, bmp_bytes(random_image(16, 8, t), 16, 8));
  }
  FeatureExtractor fx(1, FeatureOptions(), 2);
  fx.learn_background(0, {ImageView{random_image(16, 8, 9).data(), 16, 8, 1}});
  {
    FrameReader reader(fx, frames, 127);
    EXPECT_EQ(reader.next().refused_camera, -1);
  }  // destroyed without stepped(): its thread, waiting for that, stops
  FrameReader reader(fx, frames, 127);
  reader.close();
  EXPECT_THROW(reader.next(), std::logic_error);
}
