// LogSink: whole lines to one shared ostream from any thread. A line is
// built on the caller's side and written under a mutex with a flush, so the
// lines of two threads never interleave and the stream is never written by
// two threads at once.
//
//   LogSink log(&std::cerr, "xgdrl-explainer: ");
//   log.Line() << "weights v" << version;  // written at the end of the
//                                          // statement, with the prefix
//
// The ostream is borrowed and must outlive the sink. Thread-safe.
#ifndef XGDRL_COMMON_LOG_SINK_H_
#define XGDRL_COMMON_LOG_SINK_H_

#include <ostream>
#include <sstream>
#include <string>
#include <utility>

#include "common/mutex.h"

namespace xgdrl {

class LogSink {
 public:
  class LineWriter {
   public:
    explicit LineWriter(LogSink* sink) : sink_(sink) {}
    LineWriter(const LineWriter&) = delete;
    LineWriter& operator=(const LineWriter&) = delete;
    ~LineWriter() { sink_->Write(text_.str()); }
    template <typename T>
    LineWriter& operator<<(const T& value) {
      text_ << value;
      return *this;
    }

   private:
    LogSink* sink_;
    std::ostringstream text_;
  };

  // REQUIRES: out != nullptr.
  LogSink(std::ostream* out, std::string prefix)
      : out_(out), prefix_(std::move(prefix)) {}
  LogSink(const LogSink&) = delete;
  LogSink& operator=(const LogSink&) = delete;

  LineWriter Line() { return LineWriter(this); }
  // One line: prefix, text, newline, flush.
  void Write(const std::string& text) {
    MutexLock lock(&mu_);
    *out_ << prefix_ << text << std::endl;
  }

 private:
  Mutex mu_;
  std::ostream* const out_ XG_PT_GUARDED_BY(mu_);
  const std::string prefix_;
};

}  // namespace xgdrl

#endif  // XGDRL_COMMON_LOG_SINK_H_
