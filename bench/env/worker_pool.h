// A fixed set of worker threads that run one loop body over [0, n) together, in contiguous
// blocks (the calling thread takes the first): the vectorised env's step. The threads wait on a
// condition variable between calls, so a call costs one wake-up, not a thread start.
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace usvs::bench {

class WorkerPool {
 public:
  // `threads` >= 1 in all, the caller included.
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  // Runs body(i) for every i in [0, n); returns when all are done. Rethrows the first exception
  // a body threw (the other blocks still finish).
  void run(int n, const std::function<void(int)>& body);

 private:
  void work(int index);
  void run_block(int block);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  long generation_ = 0;
  int pending_ = 0;
  bool stopping_ = false;
  int n_ = 0;
  const std::function<void(int)>* body_ = nullptr;
  std::exception_ptr failure_;
};

}  // namespace usvs::bench
