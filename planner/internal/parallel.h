// Independent pieces of work on the machine's cores: the part plans of a job (planner/job.cc)
// and the machine checks and zone coverages of the job check (planner/job_check.cc).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace trowel::planner::internal {

// Calls each(i) for i in [0, count), on up to as many threads as the machine has cores (at most
// `most_threads`), each i once. Results go where each(i) puts them, so their order does not
// depend on the threads. The first exception thrown is rethrown once all have stopped.
template <typename Each>
void ForEachOnCores(size_t count, size_t most_threads, Each each) {
  std::atomic<size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&]() {
    for (size_t i = next++; i < count; i = next++) {
      try {
        each(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      }
    }
  };
  const size_t threads =
      std::min<size_t>({most_threads, std::max(1u, std::thread::hardware_concurrency()), count});
  std::vector<std::thread> pool;
  for (size_t i = 1; i < threads; ++i) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace trowel::planner::internal
