#pragma once
// The bounded worker pool `cats serve` runs simulations in, and the state one request's job
// shares between the worker that runs it and the HTTP thread that streams it.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace cats::serve {

// `workers` threads take jobs from a queue of at most `queue_limit` waiting jobs: try_submit
// refuses a job (the server answers 503) when every worker is busy and the queue is full.
class RunPool {
 public:
  RunPool(unsigned workers, unsigned queue_limit);
  ~RunPool();
  RunPool(const RunPool&) = delete;
  RunPool& operator=(const RunPool&) = delete;

  [[nodiscard]] bool try_submit(std::function<void()> job);
  struct Load {
    std::size_t running = 0;
    std::size_t queued = 0;
  };
  [[nodiscard]] Load load() const;

 private:
  void work();

  const unsigned workers_;
  const unsigned queue_limit_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> queue_;
  std::size_t running_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

// One run's or sweep's state: the latest status line (queued, progress), then the final line.
// The worker writes it, the HTTP thread reads it every tick and sets `cancel` when the client is
// gone (a write to it failed) or the request was cancelled; the worker polls `cancel`.
class Job {
 public:
  std::atomic<bool> cancel{false};

  void status(std::string line);
  void finish(std::string line);
  // Waits up to `tick` for news; returns the final line (and finished = true) or the latest status.
  [[nodiscard]] std::string next(std::chrono::milliseconds tick, bool& finished);

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::string status_;
  std::string final_;
  bool fresh_ = false;
  bool finished_ = false;
};

}  // namespace cats::serve
