#include "nn/thread_pool.h"

#include "common/check.h"

namespace xgdrl::nn {

ThreadPool::ThreadPool(int num_threads) : num_threads_(num_threads) {
  XG_CHECK(num_threads >= 1) << "num_threads " << num_threads;
  for (int t = 1; t < num_threads_; ++t) {
    workers_.emplace_back([this, t] { WorkerLoop(t); });
  }
}

ThreadPool::~ThreadPool() {
  {
    MutexLock lock(&mu_);
    stop_ = true;
  }
  start_cv_.SignalAll();
  for (std::thread& w : workers_) w.join();
}

void ThreadPool::RunShare(int thread) {
  int begin, end;
  SplitRange(job_count_, thread, num_threads_, &begin, &end);
  if (begin < end) job_fn_(job_ctx_, begin, end, thread);
}

void ThreadPool::Run(int count, RangeFn fn, void* ctx) {
  {
    MutexLock lock(&mu_);
    job_fn_ = fn;
    job_ctx_ = ctx;
    job_count_ = count;
    pending_ = num_threads_ - 1;
    ++generation_;
  }
  start_cv_.SignalAll();
  RunShare(0);
  MutexLock lock(&mu_);
  while (pending_ != 0) done_cv_.Wait(&mu_);
}

void ThreadPool::WorkerLoop(int thread) {
  uint64_t seen = 0;
  for (;;) {
    {
      MutexLock lock(&mu_);
      while (!stop_ && generation_ == seen) start_cv_.Wait(&mu_);
      if (stop_) return;
      seen = generation_;
    }
    RunShare(thread);
    bool last;
    {
      MutexLock lock(&mu_);
      last = --pending_ == 0;
    }
    if (last) done_cv_.Signal();
  }
}

}  // namespace xgdrl::nn
