#pragma once
// The project's one parallel-for: runs f(i) for i in [0, count) on up to `threads` threads
// (0 = hardware concurrency), the calling thread included, handing out indices one at a time
// (dynamic scheduling). Results must not depend on the thread count: give each index its own
// output slot and its own random stream (slung::Random(seed, index)).
#include <algorithm>
#include <atomic>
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
  auto worker = [&]() {
    for (int i = next++; i < count; i = next++) f(i);
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(nt - 1));
  for (int t = 1; t < nt; ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
}

}  // namespace slung
