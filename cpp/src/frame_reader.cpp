// The read-ahead thread of frame_reader.hpp.
#include "swarmtrack/frame_reader.hpp"

#include <chrono>
#include <stdexcept>
#include <string>
#include <utility>

namespace swarmtrack {

FrameReader::FrameReader(const FeatureExtractor& extractor, std::vector<std::vector<FrameFiles>> frames,
                         int mask_threshold)
    : extractor_(extractor), frames_(std::move(frames)), mask_threshold_(mask_threshold) {
  if (mask_threshold < 0 || mask_threshold > 255) throw std::invalid_argument("FrameReader: mask_threshold must be in 0..255");
  for (std::size_t k = 0; k < frames_.size(); ++k)
    if (static_cast<int>(frames_[k].size()) != extractor.cameras())
      throw std::invalid_argument("FrameReader: frame " + std::to_string(k) + " has " +
                                  std::to_string(frames_[k].size()) + " cameras' files, the extractor " +
                                  std::to_string(extractor.cameras()));
  for (auto& o : observations_) o = std::make_shared<Observation>();
  thread_ = std::thread([this] { work(); });
}

FrameReader::~FrameReader() { close(); }

void FrameReader::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void FrameReader::work() {
  for (std::size_t k = 0; k < frames_.size(); ++k) {
    const auto frame = static_cast<std::ptrdiff_t>(k);
    {
      // The tracker has frame k - 1 (so it no longer reads frame k - 2's maps, which frame k overwrites),
      // and next() has taken frame k - 1's result.
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [&] { return closing_ || (stepped_ >= frame - 1 && next_ >= frame); });
      if (closing_) return;
    }
    Frame f;
    f.observation = observations_[k % 2];
    std::exception_ptr error;
    const auto start = std::chrono::steady_clock::now();
    try {
      f.refused_camera = extractor_.extract_files(frames_[k], mask_threshold_, *f.observation, &f.why);
    } catch (...) {
      error = std::current_exception();
    }
    f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      frame_ = std::move(f);
      error_ = error;
      ready_ = frame;
    }
    changed_.notify_all();
  }
}

FrameReader::Frame FrameReader::next() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (next_ >= static_cast<std::ptrdiff_t>(frames_.size()))
    throw std::logic_error("FrameReader.next: all " + std::to_string(frames_.size()) + " frames are out");
  if (stepped_ < next_ - 1) throw std::logic_error("FrameReader.next: call stepped() after each tracker step");
  if (closing_) throw std::logic_error("FrameReader.next: the reader is closed");
  changed_.wait(lock, [&] { return ready_ >= next_; });
  Frame f = std::move(frame_);
  std::exception_ptr error = std::move(error_);
  frame_ = Frame{};
  error_ = nullptr;
  ++next_;
  lock.unlock();
  changed_.notify_all();
  if (error) std::rethrow_exception(error);
  return f;
}

void FrameReader::stepped() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stepped_ = next_ - 1;
  }
  changed_.notify_all();
}

}  // namespace swarmtrack
