// The tracking loop's frames, read from BMP files and extracted one frame ahead on a thread of its own.
//
// A loop frame is: take frame t's Observation, step the tracker, then score and log frame t in Python.
// Frame t + 1 is read and extracted (FeatureExtractor::extract_files: a task per file, then per camera)
// from stepped() on: the loop calls it after step t when the step keeps every core busy (its threads meet
// at spin barriers), while Python scores frame t, or just before step t when the tracker leaves a core
// free. The thread is a C++ one, so it starts the moment stepped() is called: a Python thread would first
// wait for the interpreter lock, which the loop holds while it scores.
//
// Two Observations alternate: the tracker holds the one of frame t, and the other (frame t - 1's) is
// written only from stepped() on, when step t has frame t and reads nothing older. Frames come out in
// order; a frame with a file the core's reader does not take comes out refused, for the caller to read
// the general way (which says what is wrong).
#pragma once

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "swarmtrack/features.hpp"

namespace swarmtrack {

class FrameReader {
 public:
  struct Frame {
    std::shared_ptr<Observation> observation;  // the frame's maps, or (refused) the one to fill instead
    int refused_camera = -1;                   // -1: read; else the first camera with a file not taken
    BmpRead why = BmpRead::taken;              // what read_grey_bmp did with that camera's file
    double seconds = 0;                        // the reader's wall time on the frame
  };

  // frames[k][c]: frame k's files of camera c (as extract_files takes them). The extractor must outlive
  // the reader. The thread starts at once with frame 0.
  FrameReader(const FeatureExtractor& extractor, std::vector<std::vector<FrameFiles>> frames, int mask_threshold);
  ~FrameReader();  // close()
  FrameReader(const FrameReader&) = delete;
  FrameReader& operator=(const FrameReader&) = delete;

  std::size_t frames() const { return frames_.size(); }
  // The next frame (waits for it). An exception the extraction threw is rethrown here, for its frame.
  // Throws std::logic_error when all frames are out or stepped() was not called after the last one.
  Frame next();
  // The tracker has the frame next() gave last (its step reads nothing older): the frame after it may be
  // extracted, into the buffers of the one before.
  void stepped();
  // Stops the thread after the frame in hand (idempotent).
  void close();

 private:
  void work();

  const FeatureExtractor& extractor_;
  std::vector<std::vector<FrameFiles>> frames_;
  int mask_threshold_;
  std::shared_ptr<Observation> observations_[2];
  std::mutex mutex_;
  std::condition_variable changed_;
  std::ptrdiff_t stepped_ = -1;  // the last frame whose step has returned
  std::ptrdiff_t next_ = 0;      // the frame next() gives
  std::ptrdiff_t ready_ = -1;    // the last frame the thread has finished
  Frame frame_;                  // frame ready_'s result, until next() takes it
  std::exception_ptr error_;     // frame ready_'s exception
  bool closing_ = false;
  std::thread thread_;
};

}  // namespace swarmtrack
