// What the feature sources share (edge_map.cpp, background_model.cpp, feature_extractor.cpp); internal,
// not part of the public headers.
#pragma once

#include <stdexcept>
#include <string>

namespace swarmtrack {
namespace feature_internal {

inline void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

}  // namespace feature_internal
}  // namespace swarmtrack
