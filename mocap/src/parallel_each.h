// parallel_each.h - per-index loops of mocap over sim::ThreadPool (sim/parallel.h).
#pragma once
#include <algorithm>
#include <cstddef>

#include "sim/parallel.h"

namespace mocap::detail {

/// Calls f(i) for every i in [0, n), one index per chunk (the items are whole frames or clips,
/// milliseconds each), on the pool's threads. f must write only outputs indexed by i, or lock.
template <class F>
void parallel_each(sim::ThreadPool& pool, int n, F&& f) {
  pool.parallel_for(static_cast<std::size_t>(std::max(n, 0)), 1,
                    [&f](std::size_t begin, std::size_t end) {
                      for (std::size_t i = begin; i < end; ++i) f(static_cast<int>(i));
                    });
}

/// A pool of `threads` threads [>= 1; smaller values run on the caller alone].
inline std::size_t pool_threads(int threads) {
  return static_cast<std::size_t>(std::max(threads, 1));
}

}  // namespace mocap::detail
