// sim_worker.h - one persistent worker thread that runs the crowd's step while the main thread
// renders the previous state (see docs/game.md "Frame pipeline"). The main thread hands it
// one job at a time and waits for it before touching the world again.
#pragma once
#include <pthread.h>

#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

namespace game {

class SimWorker {
 public:
  SimWorker() = default;
  SimWorker(const SimWorker&) = delete;
  SimWorker& operator=(const SimWorker&) = delete;
  ~SimWorker() {
    {
      std::lock_guard<std::mutex> lk(m_);
      stop_ = true;
    }
    cv_.notify_all();
    if (th_.joinable()) th_.join();
  }
  /// Runs `job` on the worker. Programmer error to call while a job is in flight: call
  /// wait() first.
  void start(std::function<void()> job) {
    if (!th_.joinable()) {
      th_ = std::thread([this] { loop(); });
      pthread_setname_np(th_.native_handle(), "crowd-step");  // the bench's per-thread CPU
    }
    {
      std::lock_guard<std::mutex> lk(m_);
      job_ = std::move(job);
      pending_ = true;
    }
    cv_.notify_all();
  }
  /// Blocks until the job given to start() has finished (returns at once if none).
  void wait() {
    std::unique_lock<std::mutex> lk(m_);
    done_cv_.wait(lk, [this] { return !pending_; });
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> lk(m_);
    for (;;) {
      cv_.wait(lk, [this] { return pending_ || stop_; });
      if (stop_ && !pending_) return;
      std::function<void()> job = std::move(job_);
      lk.unlock();
      job();
      lk.lock();
      pending_ = false;
      done_cv_.notify_all();
    }
  }
  std::thread th_;
  std::mutex m_;
  std::condition_variable cv_, done_cv_;
  std::function<void()> job_;
  bool pending_ = false, stop_ = false;
};

}  // namespace game
