// XG_CHECK(cond) << "message": aborts with file, line and message when cond is
// false. For programmer errors (broken invariants) only; input errors are a
// Status (common/status.h). Active in every build type.
#ifndef XGDRL_COMMON_CHECK_H_
#define XGDRL_COMMON_CHECK_H_

#include <sstream>

namespace xgdrl::internal {

class CheckFailure {
 public:
  CheckFailure(const char* file, int line, const char* condition);
  [[noreturn]] ~CheckFailure();
  std::ostream& stream() { return stream_; }

 private:
  std::ostringstream stream_;
};

// Lets the macro below be a single expression usable with <<.
struct Voidify {
  void operator&(std::ostream&) {}
};

}  // namespace xgdrl::internal

#define XG_CHECK(cond)                                                    \
  (cond) ? (void)0                                                        \
         : ::xgdrl::internal::Voidify() &                                 \
               ::xgdrl::internal::CheckFailure(__FILE__, __LINE__, #cond) \
                   .stream()

#endif  // XGDRL_COMMON_CHECK_H_
