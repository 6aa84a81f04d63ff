// Status and StatusOr<T>: the error model of every xgdrl library.
//
// A Status is OK or carries a code and a message. Errors caused by input,
// peers or I/O are returned as a Status; programmer errors are XG_CHECKed
// (common/check.h). Third-party exceptions are caught at the boundary and
// turned into a Status there.
#ifndef XGDRL_COMMON_STATUS_H_
#define XGDRL_COMMON_STATUS_H_

#include <optional>
#include <ostream>
#include <string>
#include <utility>

#include "common/check.h"

namespace xgdrl {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,     // the caller's input is wrong (flag, action, message)
  kNotFound,            // a named thing does not exist (file, actor, key)
  kOutOfRange,          // a value outside its documented range
  kFailedPrecondition,  // the system is not in a state to do this (no weights)
  kDataLoss,            // a file or message is truncated or corrupt
  kDeadlineExceeded,    // a blocking call ran out of time
  kUnavailable,         // a peer is not reachable; retrying may help
  kCancelled,           // shut down on request (SIGINT/SIGTERM)
  kInternal,            // an invariant broke in a dependency
  kPermissionDenied,    // the caller may not do this (no or wrong token, path)
};

const char* StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;  // OK
  Status(StatusCode code, std::string message)
      : code_(code), message_(std::move(message)) {}

  static Status Ok() { return Status(); }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // "INVALID_ARGUMENT: steer is NaN", or "OK".
  std::string ToString() const;

  // Returns a copy with "context: " prefixed to the message.
  Status WithContext(const std::string& context) const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline std::ostream& operator<<(std::ostream& os, const Status& s) {
  return os << s.ToString();
}

// Named constructors, as in absl.
inline Status InvalidArgumentError(std::string m) {
  return Status(StatusCode::kInvalidArgument, std::move(m));
}
inline Status NotFoundError(std::string m) {
  return Status(StatusCode::kNotFound, std::move(m));
}
inline Status OutOfRangeError(std::string m) {
  return Status(StatusCode::kOutOfRange, std::move(m));
}
inline Status FailedPreconditionError(std::string m) {
  return Status(StatusCode::kFailedPrecondition, std::move(m));
}
inline Status DataLossError(std::string m) {
  return Status(StatusCode::kDataLoss, std::move(m));
}
inline Status DeadlineExceededError(std::string m) {
  return Status(StatusCode::kDeadlineExceeded, std::move(m));
}
inline Status UnavailableError(std::string m) {
  return Status(StatusCode::kUnavailable, std::move(m));
}
inline Status CancelledError(std::string m) {
  return Status(StatusCode::kCancelled, std::move(m));
}
inline Status InternalError(std::string m) {
  return Status(StatusCode::kInternal, std::move(m));
}
inline Status PermissionDeniedError(std::string m) {
  return Status(StatusCode::kPermissionDenied, std::move(m));
}

// Holds a T or a non-OK Status.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(const Status& status) : status_(status) {  // NOLINT: implicit
    XG_CHECK(!status_.ok()) << "StatusOr built from an OK status";
  }
  StatusOr(T value) : value_(std::move(value)) {}  // NOLINT: implicit

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }

  // REQUIRES: ok().
  const T& value() const& {
    XG_CHECK(ok()) << status_.ToString();
    return *value_;
  }
  T& value() & {
    XG_CHECK(ok()) << status_.ToString();
    return *value_;
  }
  T&& value() && {
    XG_CHECK(ok()) << status_.ToString();
    return std::move(*value_);
  }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  Status status_;
  std::optional<T> value_;
};

}  // namespace xgdrl

#define XG_STATUS_CONCAT_INNER_(a, b) a##b
#define XG_STATUS_CONCAT_(a, b) XG_STATUS_CONCAT_INNER_(a, b)

// Returns from the enclosing function if expr yields a non-OK Status.
#define XG_RETURN_IF_ERROR(expr)             \
  do {                                       \
    ::xgdrl::Status xg_status_ = (expr);     \
    if (!xg_status_.ok()) return xg_status_; \
  } while (0)

// XG_ASSIGN_OR_RETURN(auto x, MakeX()); returns the error if MakeX() fails.
#define XG_ASSIGN_OR_RETURN(lhs, expr)                                      \
  XG_ASSIGN_OR_RETURN_IMPL_(XG_STATUS_CONCAT_(xg_statusor_, __LINE__), lhs, \
                            expr)
#define XG_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return tmp.status();             \
  lhs = std::move(tmp).value()

#endif  // XGDRL_COMMON_STATUS_H_
