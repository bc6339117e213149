#pragma once
// The project's one parallel-for: runs f(i) for i in [0, count) on up to `threads` threads
// (0 = hardware concurrency), the calling thread included, handing out indices one at a time
// (dynamic scheduling). Results must not depend on the thread count: give each index its own
// output slot and its own random stream (slung::Random(seed, index)). An exception of f reaches
// the caller.
#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace slung {

inline int resolve_threads(int threads) {
  return threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

template <class F>
void parallel_for(int count, int threads, F&& f) {
  if (count <= 0) return;
  const int nt = std::min(resolve_threads(threads), count);
  if (nt <= 1) {
    for (int i = 0; i < count; ++i) f(i);
    return;
  }
  std::atomic<int> next{0};
  // An exception thrown by f(i) stops handing out indices and is rethrown here after the join
  // (the one of the lowest index when several throw), as the serial loop would.
  std::mutex lock;
  int failed = count;
  std::exception_ptr error;
  auto worker = [&]() {
    for (int i = next++; i < count; i = next++) {
      try {
        f(i);
      } catch (...) {
        std::lock_guard<std::mutex> g(lock);
        if (i < failed) {
          failed = i;
          error = std::current_exception();
        }
        next = count;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(nt - 1));
  for (int t = 1; t < nt; ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace slung
