// Uniform cubic B-spline curve in R^D: C2 everywhere, so the first and
// second derivatives (velocity, acceleration) are continuous. The simulator
// uses it for position (D = 3) and for the quaternion curve (D = 4) that is
// normalized onto the unit sphere (see trajectory.hpp).
//
// Control points c_0 .. c_{M-1}, knot spacing h, origin t_start. On segment
// i (t_start + i h <= t < t_start + (i+1) h) the curve is
//   x(t) = sum_{j=0..3} B_j(s) c_{i+j},  s = (t - t_start)/h - i,
// with the uniform cubic B-spline basis B_j. Defined on
// [t_start, t_start + (M-3) h]; outside, the end segments are extrapolated.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace crvios::core {

template <int D>
class UniformBSpline {
 public:
  using Vec = Eigen::Matrix<double, D, 1>;

  UniformBSpline() = default;
  /// Needs at least 4 control points and h > 0 (throws std::invalid_argument).
  UniformBSpline(double t_start, double h, std::vector<Vec> control);

  /// Least-squares fit to samples (t_k, y_k) with knots every h over
  /// [t.front(), t.back()], regularized by
  ///   smoothing * sum_k || c_{k-1} - 2 c_k + c_{k+1} ||^2
  /// (a discrete second-derivative penalty: it also keeps knots without data
  /// determined). t must be non-decreasing with t.back() > t.front().
  static UniformBSpline fit(const std::vector<double>& t, const std::vector<Vec>& y, double h, double smoothing);

  double t_start() const { return t_start_; }
  double t_end() const { return t_start_ + (static_cast<double>(control_.size()) - 3.0) * h_; }
  double spacing() const { return h_; }
  const std::vector<Vec>& control() const { return control_; }

  /// Value and first/second time derivatives at t (any pointer may be null).
  void evaluate(double t, Vec* value, Vec* d1, Vec* d2) const;
  Vec value(double t) const {
    Vec v;
    evaluate(t, &v, nullptr, nullptr);
    return v;
  }

 private:
  double t_start_ = 0;
  double h_ = 1;
  std::vector<Vec> control_;
};

extern template class UniformBSpline<3>;
extern template class UniformBSpline<4>;

}  // namespace crvios::core
