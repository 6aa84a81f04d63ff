// Not part of the build: orchestration/check_thread_safety.py compiles it
// with -Wthread-safety and expects the analysis to refuse it, which shows
// the check would catch a guarded field read without its mutex.
#include "common/mutex.h"

namespace xgdrl {

class Counter {
 public:
  void Bump() {
    MutexLock lock(&mu_);
    ++count_;
  }
  int Peek() const { return count_; }  // the bug: no lock held

 private:
  mutable Mutex mu_;
  int count_ XG_GUARDED_BY(mu_) = 0;
};

int UseCounter() {
  Counter c;
  c.Bump();
  return c.Peek();
}

}  // namespace xgdrl
