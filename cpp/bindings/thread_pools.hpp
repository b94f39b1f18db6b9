// One persistent ThreadPool per requested thread count, shared by all batch calls of the module.
#pragma once

#include <map>
#include <memory>
#include <mutex>

#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack::bindings {

inline ThreadPool& pool_for(int threads) {
  static std::mutex mutex;
  static std::map<int, std::unique_ptr<ThreadPool>> pools;
  if (threads <= 0) threads = ThreadPool::hardware_threads();
  std::lock_guard<std::mutex> lock(mutex);
  auto& p = pools[threads];
  if (!p) p = std::make_unique<ThreadPool>(threads);
  return *p;
}

}  // namespace swarmtrack::bindings
