#include "serve/pool.hpp"

namespace cats::serve {

RunPool::RunPool(unsigned workers, unsigned queue_limit) : workers_(workers), queue_limit_(queue_limit) {
  for (unsigned i = 0; i < workers_; ++i) threads_.emplace_back([this] { work(); });
}

RunPool::~RunPool() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
}

bool RunPool::try_submit(std::function<void()> job) {
  {
    const std::lock_guard lock(mutex_);
    if (stopping_ || running_ + queue_.size() >= static_cast<std::size_t>(workers_) + queue_limit_) return false;
    queue_.push_back(std::move(job));
  }
  wake_.notify_one();
  return true;
}

RunPool::Load RunPool::load() const {
  const std::lock_guard lock(mutex_);
  return {running_, queue_.size()};
}

void RunPool::work() {
  std::unique_lock lock(mutex_);
  while (true) {
    wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (stopping_) return;
    std::function<void()> job = std::move(queue_.front());
    queue_.pop_front();
    ++running_;
    lock.unlock();
    job();  // a job catches what it throws: it reports its errors in its own final line
    job = nullptr;
    lock.lock();
    --running_;
  }
}

void Job::status(std::string line) {
  {
    const std::lock_guard lock(mutex_);
    status_ = std::move(line);
    fresh_ = true;
  }
  changed_.notify_all();
}

void Job::finish(std::string line) {
  {
    const std::lock_guard lock(mutex_);
    final_ = std::move(line);
    finished_ = true;
  }
  changed_.notify_all();
}

std::string Job::next(std::chrono::milliseconds tick, bool& finished) {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, tick, [this] { return finished_ || fresh_; });
  fresh_ = false;
  finished = finished_;
  return finished_ ? std::move(final_) : status_;
}

}  // namespace cats::serve
