// Post-hoc calibration of success probabilities: fitting monotone maps from
// a method's raw estimate to observed lap-finish frequencies, applying them,
// and their file format (proto CalibrationFile, stored as protobuf JSON).
//
// Isotonic regression is pool-adjacent-violators on pairs (raw x, observed
// y in [0, 1]) sorted by x, every pair of weight 1; ties in x are pooled
// first so that equal inputs get one value. The map is the resulting step
// function: a raw value takes the value of the last block whose raw_low is
// <= it (values below the first block take the first block's). Each block
// carries the 95% Wilson interval of its frequency, with the pairs as
// trials and the sum of their y as successes. Platt scaling fits
// y ~ sigmoid(a * logit(clamp(x)) + b) by Newton's method on the
// cross-entropy (a few samples need fewer parameters); its intervals come
// from the isotonic blocks of the same pairs.
//
// Pure functions and value types; thread-compatible.
#ifndef XGDRL_EXPLAINER_CALIBRATION_H_
#define XGDRL_EXPLAINER_CALIBRATION_H_

#include <map>
#include <string>
#include <vector>

#include "common/status.h"
#include "proto/explain.pb.h"

namespace xgdrl::explainer {

inline constexpr uint32_t kCalibrationFormatVersion = 1;

// REQUIRES: x.size() == y.size(). InvalidArgument for no pairs, a
// non-finite value or y outside [0, 1].
StatusOr<proto::MethodCalibration> FitIsotonic(const std::string& method,
                                               const std::vector<double>& x,
                                               const std::vector<double>& y);
StatusOr<proto::MethodCalibration> FitPlatt(const std::string& method,
                                            const std::vector<double>& x,
                                            const std::vector<double>& y);

// The calibrated value of raw under map, with its bin's interval.
proto::CalibratedEstimate ApplyCalibration(const proto::MethodCalibration& map,
                                           double raw);

// Wilson score interval (95%) for a possibly fractional success count.
void WilsonFraction(double successes, double n, double* low, double* high);

// Maps by method name.
class CalibrationSet {
 public:
  CalibrationSet() = default;
  // Validates every map (blocks ascending, values and intervals in [0, 1],
  // a known kind, unique method names). InvalidArgument otherwise.
  static StatusOr<CalibrationSet> FromProto(const proto::CalibrationFile& file);
  // Reads protobuf JSON. NotFound / InvalidArgument (with the path).
  static StatusOr<CalibrationSet> Load(const std::string& path);

  bool empty() const { return maps_.empty(); }
  bool has(const std::string& method) const { return maps_.count(method) > 0; }
  // REQUIRES: has(method).
  proto::CalibratedEstimate Apply(const std::string& method, double raw) const;
  const proto::CalibrationFile& file() const { return file_; }

 private:
  proto::CalibrationFile file_;
  std::map<std::string, proto::MethodCalibration> maps_;
};

// Writes file as protobuf JSON (atomically: common/atomic_file.h).
Status SaveCalibrationFile(const std::string& path,
                           const proto::CalibrationFile& file);

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_CALIBRATION_H_
