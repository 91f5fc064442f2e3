// parallel.cpp - parallel_for and ThreadPool (see parallel.h).
#include "sim/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

namespace sim {
namespace {

// True while this thread runs a loop body: a parallel_for called from there runs serially
// (no deadlock on a pool that is busy with the outer loop, no oversubscription).
thread_local bool t_in_body = false;

// One loop: chunks handed out in index order through an atomic counter.
struct Job {
  const RangeBody* body = nullptr;
  std::size_t count = 0, grain = 1, chunks = 0;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex error_mutex;
  std::exception_ptr error;

  Job(const RangeBody& b, std::size_t n, std::size_t g)
      : body(&b), count(n), grain(std::max<std::size_t>(g, 1)), chunks(n / grain) {
    if (chunks == 0 && count > 0) chunks = 1;  // count < grain: one short chunk
  }

  // Runs chunks until none is left or a body has thrown.
  void run() {
    const bool outer = t_in_body;
    t_in_body = true;
    while (!failed.load(std::memory_order_relaxed)) {
      const std::size_t c = next.fetch_add(1, std::memory_order_relaxed);
      if (c >= chunks) break;
      const std::size_t begin = c * grain;
      const std::size_t end = c + 1 == chunks ? count : begin + grain;
      try {
        (*body)(begin, end);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed.store(true, std::memory_order_relaxed);
      }
    }
    t_in_body = outer;
  }

  void rethrow() {
    if (error) std::rethrow_exception(error);
  }
};

}  // namespace

std::size_t hardware_threads() {
  static const std::size_t n = std::max(1u, std::thread::hardware_concurrency());
  return n;
}

void parallel_for(std::size_t count, std::size_t grain,
                  const std::function<void(std::size_t begin, std::size_t end)>& body) {
  Job job(body, count, grain);
  const std::size_t threads = t_in_body ? 1 : std::min(hardware_threads(), job.chunks);
  std::vector<std::thread> helpers;
  if (threads > 1) {
    helpers.reserve(threads - 1);
    try {
      for (std::size_t t = 1; t < threads; ++t) helpers.emplace_back([&job] { job.run(); });
    } catch (const std::system_error&) {
      // No more threads available: the ones started and the caller do the work.
    }
  }
  job.run();
  for (std::thread& t : helpers) t.join();
  job.rethrow();
}

struct ThreadPool::Impl {
  std::vector<std::thread> workers;
  std::mutex call_mutex;  // one loop at a time per pool
  std::mutex mutex;       // guards the fields below
  std::condition_variable wake, finished;
  Job* job = nullptr;  // the current loop, or null between loops
  std::uint64_t generation = 0;
  std::size_t active = 0;  // workers inside the current job
  bool stop = false;

  // A worker joins a loop only while it is still posted: one that wakes late (a busy machine
  // did not schedule it) finds it gone and waits for the next, so the caller never waits for a
  // thread that has not started (the caller runs every chunk left over itself).
  void worker() {
    std::uint64_t seen = 0;
    for (;;) {
      std::unique_lock<std::mutex> lock(mutex);
      wake.wait(lock, [&] { return stop || generation != seen; });
      if (stop) return;
      seen = generation;
      Job* j = job;
      if (j == nullptr) continue;
      ++active;
      lock.unlock();
      j->run();
      lock.lock();
      if (--active == 0) finished.notify_one();
    }
  }
};

ThreadPool::ThreadPool(std::size_t threads) : impl_(std::make_unique<Impl>()) {
  if (threads == 0) threads = hardware_threads();
  impl_->workers.reserve(threads - 1);
  try {
    for (std::size_t t = 1; t < threads; ++t)
      impl_->workers.emplace_back([this] { impl_->worker(); });
  } catch (const std::system_error&) {
    // Fewer threads than asked for: the pool runs with the ones it got.
  }
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->stop = true;
  }
  impl_->wake.notify_all();
  for (std::thread& t : impl_->workers) t.join();
}

std::size_t ThreadPool::threads() const {
  return impl_->workers.size() + 1;
}

void ThreadPool::parallel_for(std::size_t count, std::size_t grain,
                              const std::function<void(std::size_t begin, std::size_t end)>& body) {
  Job job(body, count, grain);
  if (t_in_body || job.chunks <= 1 || impl_->workers.empty()) {
    job.run();
    job.rethrow();
    return;
  }
  std::lock_guard<std::mutex> call(impl_->call_mutex);
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->job = &job;
    ++impl_->generation;
  }
  impl_->wake.notify_all();
  job.run();
  {
    // Every chunk has been taken; withdraw the loop, then wait for the workers still in it.
    std::unique_lock<std::mutex> lock(impl_->mutex);
    impl_->job = nullptr;
    impl_->finished.wait(lock, [&] { return impl_->active == 0; });
  }
  job.rethrow();
}

}  // namespace sim
