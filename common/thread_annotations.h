// Clang thread-safety annotations (-Wthread-safety; see
// https://clang.llvm.org/docs/ThreadSafetyAnalysis.html). Under other
// compilers they expand to nothing. Use them with xgdrl::Mutex
// (common/mutex.h): libstdc++'s std::mutex carries no capability attribute.
//
//   Mutex mu_;
//   int count_ XG_GUARDED_BY(mu_) = 0;
//   void Bump() XG_EXCLUDES(mu_) { MutexLock lock(&mu_); ++count_; }
#ifndef XGDRL_COMMON_THREAD_ANNOTATIONS_H_
#define XGDRL_COMMON_THREAD_ANNOTATIONS_H_

#if defined(__clang__)
#define XG_THREAD_ANNOTATION(x) __attribute__((x))
#else
#define XG_THREAD_ANNOTATION(x)
#endif

#define XG_CAPABILITY(name) XG_THREAD_ANNOTATION(capability(name))
#define XG_SCOPED_CAPABILITY XG_THREAD_ANNOTATION(scoped_lockable)
#define XG_GUARDED_BY(mu) XG_THREAD_ANNOTATION(guarded_by(mu))
#define XG_PT_GUARDED_BY(mu) XG_THREAD_ANNOTATION(pt_guarded_by(mu))
#define XG_REQUIRES(...) XG_THREAD_ANNOTATION(requires_capability(__VA_ARGS__))
#define XG_ACQUIRE(...) XG_THREAD_ANNOTATION(acquire_capability(__VA_ARGS__))
#define XG_RELEASE(...) XG_THREAD_ANNOTATION(release_capability(__VA_ARGS__))
#define XG_EXCLUDES(...) XG_THREAD_ANNOTATION(locks_excluded(__VA_ARGS__))
#define XG_NO_THREAD_SAFETY_ANALYSIS \
  XG_THREAD_ANNOTATION(no_thread_safety_analysis)

#endif  // XGDRL_COMMON_THREAD_ANNOTATIONS_H_
