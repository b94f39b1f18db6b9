// The FeatureExtractor as the module holds it (bind_features.cpp), shared with bind_frame_reader.cpp.
#pragma once

#include <utility>
#include <vector>

#include "swarmtrack/features.hpp"

namespace swarmtrack::bindings {

// The extractor plus the image size each camera expects (0 x 0: any).
struct Extractor {
  FeatureExtractor core;
  std::vector<std::pair<int, int>> sizes;
};

}  // namespace swarmtrack::bindings
