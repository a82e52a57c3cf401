#include "crvios/core/spline/bspline.hpp"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace crvios::core {

namespace {

struct Basis {
  double b[4], d1[4], d2[4];
};

Basis basis(double s) {
  Basis out;
  const double s2 = s * s, s3 = s2 * s, u = 1.0 - s;
  out.b[0] = u * u * u / 6.0;
  out.b[1] = (3.0 * s3 - 6.0 * s2 + 4.0) / 6.0;
  out.b[2] = (-3.0 * s3 + 3.0 * s2 + 3.0 * s + 1.0) / 6.0;
  out.b[3] = s3 / 6.0;
  out.d1[0] = -0.5 * u * u;
  out.d1[1] = 1.5 * s2 - 2.0 * s;
  out.d1[2] = -1.5 * s2 + s + 0.5;
  out.d1[3] = 0.5 * s2;
  out.d2[0] = u;
  out.d2[1] = 3.0 * s - 2.0;
  out.d2[2] = -3.0 * s + 1.0;
  out.d2[3] = s;
  return out;
}

/// Segment index and local parameter of t (end segments extend outwards).
void locate(double t, double t_start, double h, size_t count, size_t& i, double& s) {
  const double x = (t - t_start) / h;
  const double last = static_cast<double>(count) - 4.0;
  const double seg = std::clamp(std::floor(x), 0.0, last);
  i = static_cast<size_t>(seg);
  s = x - seg;
}

}  // namespace

template <int D>
UniformBSpline<D>::UniformBSpline(double t_start, double h, std::vector<Vec> control)
    : t_start_(t_start), h_(h), control_(std::move(control)) {
  if (control_.size() < 4) throw std::invalid_argument("a cubic B-spline needs at least 4 control points");
  if (!(h > 0)) throw std::invalid_argument("B-spline knot spacing must be > 0");
}

template <int D>
void UniformBSpline<D>::evaluate(double t, Vec* value, Vec* d1, Vec* d2) const {
  size_t i = 0;
  double s = 0;
  locate(t, t_start_, h_, control_.size(), i, s);
  const Basis B = basis(s);
  if (value) {
    value->setZero();
    for (int j = 0; j < 4; ++j) *value += B.b[j] * control_[i + j];
  }
  if (d1) {
    d1->setZero();
    for (int j = 0; j < 4; ++j) *d1 += B.d1[j] * control_[i + j];
    *d1 /= h_;
  }
  if (d2) {
    d2->setZero();
    for (int j = 0; j < 4; ++j) *d2 += B.d2[j] * control_[i + j];
    *d2 /= h_ * h_;
  }
}

template <int D>
UniformBSpline<D> UniformBSpline<D>::fit(const std::vector<double>& t, const std::vector<Vec>& y, double h,
                                         double smoothing) {
  if (t.size() != y.size() || t.size() < 2) throw std::invalid_argument("B-spline fit needs >= 2 samples");
  if (!(h > 0)) throw std::invalid_argument("B-spline knot spacing must be > 0");
  const double t0 = t.front(), span = t.back() - t0;
  if (!(span > 0)) throw std::invalid_argument("B-spline fit needs a positive time span");
  const size_t segments = static_cast<size_t>(std::ceil(span / h - 1e-9));
  const size_t M = std::max<size_t>(segments, 1) + 3;

  // Normal equations (A^T A + smoothing D^T D) c = A^T y, one solve per
  // dimension with the same banded matrix.
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(t.size() * 16 + M * 9);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(M), D);
  for (size_t k = 0; k < t.size(); ++k) {
    size_t i = 0;
    double s = 0;
    locate(t[k], t0, h, M, i, s);
    const Basis B = basis(s);
    for (int a = 0; a < 4; ++a) {
      const auto ra = static_cast<int>(i) + a;
      rhs.row(ra) += B.b[a] * y[k].transpose();
      for (int b = 0; b < 4; ++b) triplets.emplace_back(ra, static_cast<int>(i) + b, B.b[a] * B.b[b]);
    }
  }
  const double second_diff[3] = {1.0, -2.0, 1.0};
  for (size_t k = 1; k + 1 < M; ++k)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        triplets.emplace_back(static_cast<int>(k) - 1 + a, static_cast<int>(k) - 1 + b,
                              smoothing * second_diff[a] * second_diff[b]);
  // A tiny ridge keeps the system definite when smoothing is 0 and a knot
  // interval holds no sample.
  for (size_t k = 0; k < M; ++k) triplets.emplace_back(static_cast<int>(k), static_cast<int>(k), 1e-12);

  Eigen::SparseMatrix<double> N(static_cast<Eigen::Index>(M), static_cast<Eigen::Index>(M));
  N.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(N);
  if (solver.info() != Eigen::Success) throw std::runtime_error("B-spline fit: normal equations not definite");
  const Eigen::MatrixXd c = solver.solve(rhs);
  std::vector<Vec> control(M);
  for (size_t k = 0; k < M; ++k) control[k] = c.row(static_cast<Eigen::Index>(k)).transpose();
  return UniformBSpline(t0, h, std::move(control));
}

template class UniformBSpline<3>;
template class UniformBSpline<4>;

}  // namespace crvios::core
