// parallel.h - the one parallel-for of the libraries: runs a loop body over index ranges on
// several threads. Used by mocap (meshes, clip distances, retrieval) and the crowd step.
//
// Semantics shared by both entry points:
// - body(begin, end) is called for disjoint ranges that together cover [0, count) exactly once.
// - The ranges depend only on count and grain, never on the number of threads: chunk c is
//   [c * grain, (c + 1) * grain), and the last chunk also takes the remainder, so every chunk
//   holds >= grain items. A body that writes only outputs indexed by its range therefore gives
//   the same results on 1 or N threads.
// - count <= grain runs body(0, count) once on the calling thread (count == 0: no call).
// - The calling thread works too; chunks are handed out in order to whichever thread is free.
// - If a body throws, no further chunks start, the running ones finish, and the first exception
//   is rethrown to the caller of parallel_for.
// - Nested calls (parallel_for from inside a body) run serially on the thread that calls them.
#pragma once
#include <cstddef>
#include <functional>
#include <memory>

namespace sim {

/// Loop body: processes items [begin, end).
using RangeBody = std::function<void(std::size_t begin, std::size_t end)>;

/// Threads the free parallel_for may use: std::thread::hardware_concurrency(), at least 1.
std::size_t hardware_threads();

/// Runs body over [0, count) in chunks of >= grain items on up to hardware_threads() threads
/// (fresh threads per call; see ThreadPool to keep them). grain: items per chunk [>= 1; 0 is
/// read as 1]; pick it so one chunk costs well over a microsecond.
void parallel_for(std::size_t count, std::size_t grain,
                  const std::function<void(std::size_t begin, std::size_t end)>& body);

/// A fixed set of worker threads kept alive between parallel_for calls. Calls from several
/// threads on one pool are served one after another. Not copyable or movable.
class ThreadPool {
 public:
  /// threads: threads that run bodies, the calling one included [>= 1; 0 = hardware_threads()].
  /// ThreadPool(1) starts no worker and runs every loop on the caller.
  explicit ThreadPool(std::size_t threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  /// Threads that run bodies, the calling one included.
  std::size_t threads() const;

  /// As sim::parallel_for, on this pool's threads (at most threads() of them).
  void parallel_for(std::size_t count, std::size_t grain,
                    const std::function<void(std::size_t begin, std::size_t end)>& body);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sim
