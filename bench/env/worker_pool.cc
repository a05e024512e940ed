#include "bench/env/worker_pool.h"

#include <algorithm>

namespace usvs::bench {

WorkerPool::WorkerPool(int threads) {
  for (int t = 1; t < std::max(1, threads); ++t) workers_.emplace_back([this, t] { work(t); });
}

WorkerPool::~WorkerPool() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  start_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void WorkerPool::run_block(int block) {
  const int blocks = threads();
  const int begin = static_cast<int>(static_cast<long>(n_) * block / blocks);
  const int end = static_cast<int>(static_cast<long>(n_) * (block + 1) / blocks);
  try {
    for (int i = begin; i < end; ++i) (*body_)(i);
  } catch (...) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!failure_) failure_ = std::current_exception();
  }
}

void WorkerPool::work(int index) {
  long seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
    }
    run_block(index);
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) done_.notify_one();
    }
  }
}

void WorkerPool::run(int n, const std::function<void(int)>& body) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    n_ = n;
    body_ = &body;
    failure_ = nullptr;
    pending_ = static_cast<int>(workers_.size());
    ++generation_;
  }
  start_.notify_all();
  run_block(0);
  std::exception_ptr failure;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return pending_ == 0; });
    failure = failure_;
    body_ = nullptr;
  }
  if (failure) std::rethrow_exception(failure);
}

}  // namespace usvs::bench
