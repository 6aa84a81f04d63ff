// Finite-difference gradient checking in double precision for nn tests.
#ifndef XGDRL_TESTS_NN_GRADCHECK_H_
#define XGDRL_TESTS_NN_GRADCHECK_H_

#include <algorithm>
#include <cmath>
#include <functional>

namespace xgdrl::nn::testing {

// |a - b| / max(|a|, |b|, floor): relative error; below |floor| it becomes an
// absolute error (rounding in the numeric derivative is ~1e-10 absolute).
inline double RelativeError(double a, double b, double floor = 1e-3) {
  return std::abs(a - b) / std::max({std::abs(a), std::abs(b), floor});
}

// Central difference of f at *x with step h (restores *x).
inline double CentralDifference(const std::function<double()>& f, double* x,
                                double h = 1e-6) {
  const double saved = *x;
  *x = saved + h;
  const double plus = f();
  *x = saved - h;
  const double minus = f();
  *x = saved;
  return (plus - minus) / (2 * h);
}

}  // namespace xgdrl::nn::testing

#endif  // XGDRL_TESTS_NN_GRADCHECK_H_
