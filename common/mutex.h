// Mutex, MutexLock and CondVar: std::mutex and std::condition_variable with
// the clang thread-safety annotations (common/thread_annotations.h), so
// that fields marked XG_GUARDED_BY are checked at compile time by the
// -Wthread-safety build (orchestration/check_thread_safety.py).
//
//   Mutex mu_;
//   CondVar cv_;
//   std::deque<Job> jobs_ XG_GUARDED_BY(mu_);
//   ...
//   MutexLock lock(&mu_);
//   while (jobs_.empty()) cv_.Wait(&mu_);
#ifndef XGDRL_COMMON_MUTEX_H_
#define XGDRL_COMMON_MUTEX_H_

#include <chrono>
#include <condition_variable>
#include <mutex>

#include "common/thread_annotations.h"

namespace xgdrl {

class XG_CAPABILITY("mutex") Mutex {
 public:
  Mutex() = default;
  Mutex(const Mutex&) = delete;
  Mutex& operator=(const Mutex&) = delete;

  void Lock() XG_ACQUIRE() { mu_.lock(); }
  void Unlock() XG_RELEASE() { mu_.unlock(); }

 private:
  friend class CondVar;
  std::mutex mu_;
};

// Holds `mu` for its scope.
class XG_SCOPED_CAPABILITY MutexLock {
 public:
  explicit MutexLock(Mutex* mu) XG_ACQUIRE(mu) : mu_(mu) { mu_->Lock(); }
  ~MutexLock() XG_RELEASE() { mu_->Unlock(); }
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;

 private:
  Mutex* const mu_;
};

class CondVar {
 public:
  // Releases *mu while waiting and holds it again on return (spurious
  // wake-ups included: wait in a loop on the condition).
  void Wait(Mutex* mu) XG_REQUIRES(mu) {
    std::unique_lock<std::mutex> lock(mu->mu_, std::adopt_lock);
    cv_.wait(lock);
    lock.release();  // still held: the caller's MutexLock unlocks
  }
  // As Wait, for at most `timeout`; false if it timed out.
  template <typename Rep, typename Period>
  bool WaitFor(Mutex* mu, std::chrono::duration<Rep, Period> timeout)
      XG_REQUIRES(mu) {
    std::unique_lock<std::mutex> lock(mu->mu_, std::adopt_lock);
    const bool woken =
        cv_.wait_for(lock, timeout) == std::cv_status::no_timeout;
    lock.release();
    return woken;
  }
  void Signal() { cv_.notify_one(); }
  void SignalAll() { cv_.notify_all(); }

 private:
  std::condition_variable cv_;
};

}  // namespace xgdrl

#endif  // XGDRL_COMMON_MUTEX_H_
