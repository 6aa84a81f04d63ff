// A fixed-size thread pool for data-parallel loops over a batch.
//
// ThreadPool(n) starts n-1 worker threads; the calling thread is the n-th
// participant, so ThreadPool(1) runs everything inline with no threads.
// ParallelRange splits [0, count) into num_threads() contiguous ranges,
// calls fn(begin, end, thread_index) once per non-empty range, and blocks
// until all have returned. thread_index is in [0, num_threads()) and is
// stable for a given range split, so callers can keep per-thread scratch.
//
// Thread safety: one ParallelRange at a time per pool (callers that share a
// pool must not call it concurrently; the nn module calls it from the one
// thread that owns the networks). Workers sleep on a condition variable, so
// an idle pool costs no CPU. The destructor joins the workers.
#ifndef XGDRL_NN_THREAD_POOL_H_
#define XGDRL_NN_THREAD_POOL_H_

#include <cstdint>
#include <thread>
#include <vector>

#include "common/mutex.h"

namespace xgdrl::nn {

class ThreadPool {
 public:
  explicit ThreadPool(int num_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return num_threads_; }

  // fn(int begin, int end, int thread). Runs inline when count <= 1 or the
  // pool has one thread. No heap allocation.
  template <typename F>
  void ParallelRange(int count, F&& fn) {
    if (num_threads_ == 1 || count <= 1) {
      if (count > 0) fn(0, count, 0);
      return;
    }
    Run(count, &Trampoline<std::remove_reference_t<F>>, &fn);
  }

 private:
  using RangeFn = void (*)(void* ctx, int begin, int end, int thread);
  template <typename F>
  static void Trampoline(void* ctx, int begin, int end, int thread) {
    (*static_cast<F*>(ctx))(begin, end, thread);
  }

  void Run(int count, RangeFn fn, void* ctx);
  void WorkerLoop(int thread);
  void RunShare(int thread);

  const int num_threads_;
  std::vector<std::thread> workers_;
  Mutex mu_;
  CondVar start_cv_;
  CondVar done_cv_;
  uint64_t generation_ XG_GUARDED_BY(mu_) = 0;  // bumped per job
  int pending_ XG_GUARDED_BY(mu_) = 0;          // workers still running the job
  bool stop_ XG_GUARDED_BY(mu_) = false;
  // The current job; written under mu_ before generation_ is bumped, read
  // by workers after they saw the new generation (so not annotated).
  RangeFn job_fn_ = nullptr;
  void* job_ctx_ = nullptr;
  int job_count_ = 0;
};

// Splits [0, count) into parts: range of part i of n.
inline void SplitRange(int count, int part, int parts, int* begin, int* end) {
  *begin = static_cast<int>(int64_t{count} * part / parts);
  *end = static_cast<int>(int64_t{count} * (part + 1) / parts);
}

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_THREAD_POOL_H_
