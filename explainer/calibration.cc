#include "explainer/calibration.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

#include "common/atomic_file.h"
#include "nn/io/weights_file.h"

namespace xgdrl::explainer {
namespace {

constexpr double kZ = 1.959963984540054;  // 95%
constexpr double kLogitClamp = 1e-4;      // Platt: raw clamped to [c, 1 - c]

Status CheckPairs(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size()) {
    return InvalidArgumentError("calibration needs as many targets as values");
  }
  if (x.empty()) return InvalidArgumentError("no calibration pairs");
  for (size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]) || y[i] < 0 || y[i] > 1) {
      return InvalidArgumentError("calibration pair " + std::to_string(i) +
                                  " is not finite or its target is outside "
                                  "[0, 1]");
    }
  }
  return Status::Ok();
}

double Logit(double p) {
  p = std::clamp(p, kLogitClamp, 1 - kLogitClamp);
  return std::log(p / (1 - p));
}

double Sigmoid(double z) { return 1.0 / (1.0 + std::exp(-z)); }

// Index of the block a raw value falls in (see the header).
size_t BlockOf(const proto::MethodCalibration& map, double raw) {
  size_t b = 0;
  for (int i = 0; i < map.blocks_size(); ++i) {
    if (map.blocks(i).raw_low() <= raw) b = static_cast<size_t>(i);
  }
  return b;
}

}  // namespace

void WilsonFraction(double successes, double n, double* low, double* high) {
  if (n <= 0) {
    *low = 0;
    *high = 1;
    return;
  }
  const double p = std::clamp(successes / n, 0.0, 1.0);
  const double z2 = kZ * kZ;
  const double denom = 1 + z2 / n;
  const double center = (p + z2 / (2 * n)) / denom;
  const double half =
      kZ * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom;
  *low = std::max(0.0, center - half);
  *high = std::min(1.0, center + half);
}

StatusOr<proto::MethodCalibration> FitIsotonic(const std::string& method,
                                               const std::vector<double>& x,
                                               const std::vector<double>& y) {
  XG_RETURN_IF_ERROR(CheckPairs(x, y));
  std::vector<size_t> order(x.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return x[a] < x[b]; });
  struct Block {
    double lo, hi, sum;
    double n;
    double mean() const { return sum / n; }
  };
  std::vector<Block> blocks;
  for (size_t k = 0; k < order.size(); ++k) {
    const size_t i = order[k];
    if (!blocks.empty() && blocks.back().hi == x[i]) {  // tie: pool
      blocks.back().sum += y[i];
      blocks.back().n += 1;
    } else {
      blocks.push_back({x[i], x[i], y[i], 1});
    }
    // Pool adjacent violators (non-decreasing means).
    while (blocks.size() >= 2 &&
           blocks[blocks.size() - 2].mean() >= blocks.back().mean()) {
      Block last = blocks.back();
      blocks.pop_back();
      Block& prev = blocks.back();
      prev.hi = last.hi;
      prev.sum += last.sum;
      prev.n += last.n;
    }
  }
  proto::MethodCalibration map;
  map.set_method(method);
  map.set_kind(proto::MethodCalibration::ISOTONIC);
  map.set_pairs(static_cast<uint32_t>(x.size()));
  map.set_base_rate(std::accumulate(y.begin(), y.end(), 0.0) / y.size());
  for (const Block& b : blocks) {
    proto::CalibrationBlock* out = map.add_blocks();
    out->set_raw_low(b.lo);
    out->set_raw_high(b.hi);
    out->set_value(b.mean());
    out->set_count(static_cast<uint32_t>(b.n));
    out->set_successes(b.sum);
    double low, high;
    WilsonFraction(b.sum, b.n, &low, &high);
    out->set_wilson_low(low);
    out->set_wilson_high(high);
  }
  return map;
}

StatusOr<proto::MethodCalibration> FitPlatt(const std::string& method,
                                            const std::vector<double>& x,
                                            const std::vector<double>& y) {
  XG_ASSIGN_OR_RETURN(proto::MethodCalibration map, FitIsotonic(method, x, y));
  // Newton's method on the mean cross-entropy of sigmoid(a * z + b), with a
  // small ridge towards the identity map (a = 1, b = 0) so that separable or
  // one-class data stays finite.
  double a = 1, b = 0;
  const double ridge = 1e-2;
  const double n = static_cast<double>(x.size());
  for (int iter = 0; iter < 100; ++iter) {
    double ga = ridge * (a - 1), gb = ridge * b, haa = ridge, hab = 0,
           hbb = ridge;
    for (size_t i = 0; i < x.size(); ++i) {
      const double z = Logit(x[i]);
      const double p = Sigmoid(a * z + b);
      const double r = (p - y[i]) / n;
      const double w = std::max(p * (1 - p), 1e-12) / n;
      ga += r * z;
      gb += r;
      haa += w * z * z;
      hab += w * z;
      hbb += w;
    }
    const double det = haa * hbb - hab * hab;
    if (!(det > 0)) break;
    const double da = (hbb * ga - hab * gb) / det;
    const double db = (haa * gb - hab * ga) / det;
    a -= da;
    b -= db;
    if (std::fabs(da) + std::fabs(db) < 1e-10) break;
  }
  if (!std::isfinite(a) || !std::isfinite(b)) {
    return InternalError("Platt scaling of " + method + " did not converge");
  }
  map.set_kind(proto::MethodCalibration::PLATT);
  map.set_platt_a(a);
  map.set_platt_b(b);
  return map;
}

proto::CalibratedEstimate ApplyCalibration(const proto::MethodCalibration& map,
                                           double raw) {
  proto::CalibratedEstimate e;
  e.set_method(map.method());
  e.set_raw(raw);
  if (map.blocks_size() == 0) return e;
  const proto::CalibrationBlock& block =
      map.blocks(static_cast<int>(BlockOf(map, raw)));
  e.set_value(map.kind() == proto::MethodCalibration::PLATT
                  ? Sigmoid(map.platt_a() * Logit(raw) + map.platt_b())
                  : block.value());
  e.set_low(block.wilson_low());
  e.set_high(block.wilson_high());
  e.set_bin_states(block.count());
  return e;
}

StatusOr<CalibrationSet> CalibrationSet::FromProto(
    const proto::CalibrationFile& file) {
  if (file.format_version() != kCalibrationFormatVersion) {
    return InvalidArgumentError("calibration format version " +
                                std::to_string(file.format_version()) +
                                " (this build reads 1)");
  }
  CalibrationSet set;
  set.file_ = file;
  for (const proto::MethodCalibration& m : file.methods()) {
    const std::string where = "calibration of '" + m.method() + "'";
    if (m.method().empty() || set.maps_.count(m.method()) > 0) {
      return InvalidArgumentError(where + ": empty or repeated method name");
    }
    if (m.kind() != proto::MethodCalibration::ISOTONIC &&
        m.kind() != proto::MethodCalibration::PLATT) {
      return InvalidArgumentError(where + ": unknown kind");
    }
    if (m.blocks_size() == 0) return InvalidArgumentError(where + ": no bins");
    if (m.kind() == proto::MethodCalibration::PLATT &&
        !(std::isfinite(m.platt_a()) && std::isfinite(m.platt_b()))) {
      return InvalidArgumentError(where + ": non-finite Platt parameters");
    }
    double previous_value = -1, previous_low = -INFINITY;
    for (const proto::CalibrationBlock& b : m.blocks()) {
      auto unit = [](double v) { return v >= 0 && v <= 1; };
      if (!std::isfinite(b.raw_low()) || !std::isfinite(b.raw_high()) ||
          b.raw_low() > b.raw_high() || b.raw_low() <= previous_low ||
          !unit(b.value()) || !unit(b.wilson_low()) || !unit(b.wilson_high()) ||
          b.value() < previous_value) {
        return InvalidArgumentError(where +
                                    ": bins are not ascending and monotone "
                                    "with values in [0, 1]");
      }
      previous_value = b.value();
      previous_low = b.raw_low();
    }
    set.maps_.emplace(m.method(), m);
  }
  return set;
}

StatusOr<CalibrationSet> CalibrationSet::Load(const std::string& path) {
  std::ifstream in(path);
  if (!in) return NotFoundError("cannot open calibration file " + path);
  std::stringstream text;
  text << in.rdbuf();
  if (text.str().size() > (16u << 20)) {
    return InvalidArgumentError(path + ": calibration file above 16 MiB");
  }
  proto::CalibrationFile file;
  const auto parsed =
      google::protobuf::util::JsonStringToMessage(text.str(), &file);
  if (!parsed.ok()) {
    return InvalidArgumentError(
        path + ": not a calibration file: " + std::string(parsed.message()));
  }
  StatusOr<CalibrationSet> set = FromProto(file);
  if (!set.ok()) return set.status().WithContext(path);
  return set;
}

proto::CalibratedEstimate CalibrationSet::Apply(const std::string& method,
                                                double raw) const {
  return ApplyCalibration(maps_.at(method), raw);
}

Status SaveCalibrationFile(const std::string& path,
                           const proto::CalibrationFile& file) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  const auto printed =
      google::protobuf::util::MessageToJsonString(file, &json, options);
  if (!printed.ok()) {
    return InternalError("cannot print the calibration file: " +
                         std::string(printed.message()));
  }
  return WriteFileAtomically(path, json);
}

}  // namespace xgdrl::explainer
