// The module's batch calls run on the process's shared pools (ThreadPool::shared).
#pragma once

#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack::bindings {

inline ThreadPool& pool_for(int threads) { return *ThreadPool::shared(threads); }

}  // namespace swarmtrack::bindings
