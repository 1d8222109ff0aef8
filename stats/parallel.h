// The one parallel-for of pcid: runs independent tasks on a few threads. Every library that
// works in parallel (the bootstrap, the fits, the scoring stages, the Python batch scorer, many
// runs at once) uses it. Each task writes only its own output slot, so results do not depend on
// the number of threads or on scheduling.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

namespace pcid::stats {

// Calls task(i) for i in [0, n) on up to `threads` threads (the caller's among them), each task
// exactly once; after an exception no further task starts, and the first one is rethrown.
template <typename F>
void ParallelFor(std::int64_t n, int threads, F&& task) {
  std::atomic<std::int64_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (std::int64_t i = next++; i < n; i = next++) {
      try {
        task(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
    }
  };
  const int t = static_cast<int>(std::max<std::int64_t>(1, std::min<std::int64_t>(threads, n)));
  std::vector<std::thread> pool;
  for (int k = 1; k < t; ++k) {
    try {
      pool.emplace_back(worker);
    } catch (const std::system_error&) {
      break;  // no thread to be had: the threads there are take the remaining tasks
    }
  }
  worker();
  for (std::thread& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace pcid::stats
