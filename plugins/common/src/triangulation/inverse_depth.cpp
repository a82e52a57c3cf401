#include "crvios/common/triangulation/inverse_depth.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace crvios::common {

const char* to_string(TriangulationStatus status) {
  switch (status) {
    case TriangulationStatus::Ok: return "ok";
    case TriangulationStatus::TooFewObservations: return "too few observations";
    case TriangulationStatus::BadInitialGuess: return "bad initial guess";
    case TriangulationStatus::BehindCamera: return "behind a camera";
    case TriangulationStatus::TooFar: return "too far";
    case TriangulationStatus::LargeError: return "large reprojection error";
    case TriangulationStatus::LowParallax: return "low parallax";
    case TriangulationStatus::NotFinite: return "not finite";
  }
  return "?";
}

bool triangulate_linear(const std::vector<BearingObservation>& observations, Eigen::Vector3d* p_a) {
  // Each observation gives two independent rows of [x]_x (R p + t) = 0 with
  // x = (u, v, 1):  (R0 - u R2) p = u t2 - t0 and (R1 - v R2) p = v t2 - t1.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const BearingObservation& o : observations) {
    const double u = o.xy.x(), v = o.xy.y();
    const Eigen::RowVector3d r0 = o.R_c_a.row(0) - u * o.R_c_a.row(2);
    const Eigen::RowVector3d r1 = o.R_c_a.row(1) - v * o.R_c_a.row(2);
    const double b0 = u * o.t_c_a.z() - o.t_c_a.x();
    const double b1 = v * o.t_c_a.z() - o.t_c_a.y();
    A += r0.transpose() * r0 + r1.transpose() * r1;
    b += r0.transpose() * b0 + r1.transpose() * b1;
  }
  Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
  if (ldlt.info() != Eigen::Success || ldlt.vectorD().minCoeff() <= 1e-12 * std::max(1.0, A.trace())) return false;
  *p_a = ldlt.solve(b);
  return p_a->allFinite();
}

namespace {

/// Residuals (2 per observation) and the Jacobian wrt (alpha, beta, rho).
/// h = R (alpha, beta, 1) + rho t is rho * p_c, so the predicted image point
/// is h.xy / h.z; returns false when some h.z <= 0.
bool evaluate(const std::vector<BearingObservation>& obs, const Eigen::Vector3d& x, Eigen::VectorXd* r,
              Eigen::MatrixXd* J) {
  const Eigen::Vector3d ab1(x.x(), x.y(), 1.0);
  for (size_t k = 0; k < obs.size(); ++k) {
    const Eigen::Vector3d h = obs[k].R_c_a * ab1 + x.z() * obs[k].t_c_a;
    if (!(h.z() > 1e-9)) return false;
    const double iz = 1.0 / h.z();
    r->segment<2>(2 * k) = Eigen::Vector2d(h.x() * iz, h.y() * iz) - obs[k].xy;
    if (J) {
      Eigen::Matrix<double, 2, 3> Jh;
      Jh << iz, 0.0, -h.x() * iz * iz, 0.0, iz, -h.y() * iz * iz;
      Eigen::Matrix3d dh;
      dh.col(0) = obs[k].R_c_a.col(0);
      dh.col(1) = obs[k].R_c_a.col(1);
      dh.col(2) = obs[k].t_c_a;
      J->block<2, 3>(2 * k, 0) = Jh * dh;
    }
  }
  return true;
}

}  // namespace

TriangulationResult triangulate_inverse_depth(const std::vector<BearingObservation>& obs,
                                              const TriangulationOptions& options) {
  TriangulationResult res;
  if (obs.size() < 2) return res;
  Eigen::Vector3d p0;
  if (!triangulate_linear(obs, &p0) || !(p0.z() > options.min_depth)) {
    res.status = TriangulationStatus::BadInitialGuess;
    return res;
  }
  Eigen::Vector3d x(p0.x() / p0.z(), p0.y() / p0.z(), 1.0 / p0.z());
  const Eigen::Index m = static_cast<Eigen::Index>(2 * obs.size());
  Eigen::VectorXd r(m), r_new(m);
  Eigen::MatrixXd J(m, 3);
  if (!evaluate(obs, x, &r, &J)) {
    res.status = TriangulationStatus::BadInitialGuess;
    return res;
  }
  double cost = r.squaredNorm();
  double lambda = 1e-3;
  int it = 0;
  for (; it < options.max_iterations; ++it) {
    const Eigen::Matrix3d H = J.transpose() * J;
    const Eigen::Vector3d g = J.transpose() * r;
    bool accepted = false;
    Eigen::Vector3d step = Eigen::Vector3d::Zero();
    // Raise the damping until a step lowers the cost (at most a few tries).
    for (int tries = 0; tries < 8 && !accepted; ++tries) {
      Eigen::Matrix3d Hd = H;
      Hd.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
      step = -Hd.ldlt().solve(g);
      if (!step.allFinite()) break;
      const Eigen::Vector3d x_new = x + step;
      if (evaluate(obs, x_new, &r_new, nullptr) && r_new.squaredNorm() < cost) {
        x = x_new;
        cost = r_new.squaredNorm();
        lambda = std::max(lambda / 10.0, 1e-10);
        accepted = true;
      } else {
        lambda *= 10.0;
      }
    }
    if (!accepted) break;
    evaluate(obs, x, &r, &J);
    if (step.norm() < options.convergence_step) {
      ++it;
      break;
    }
  }
  res.iterations = it;
  res.inverse_depth = x;
  if (!x.allFinite()) {
    res.status = TriangulationStatus::NotFinite;
    return res;
  }
  if (!(x.z() > 1.0 / options.max_depth)) {
    res.status = TriangulationStatus::TooFar;
    return res;
  }
  res.p_a = Eigen::Vector3d(x.x(), x.y(), 1.0) / x.z();
  for (const BearingObservation& o : obs) {
    if (!((o.R_c_a * res.p_a + o.t_c_a).z() > options.min_depth)) {
      res.status = TriangulationStatus::BehindCamera;
      return res;
    }
  }
  res.rms_error = std::sqrt(cost / static_cast<double>(obs.size()));
  if (res.rms_error > options.max_rms_error) {
    res.status = TriangulationStatus::LargeError;
    return res;
  }
  if (options.min_parallax_rad > 0.0) {
    // Largest angle between the anchor ray and any other ray, in the anchor frame.
    const Eigen::Vector3d ray_a = res.p_a.normalized();
    double best = 0.0;
    for (const BearingObservation& o : obs) {
      const Eigen::Vector3d centre_a = -o.R_c_a.transpose() * o.t_c_a;
      const Eigen::Vector3d ray = (res.p_a - centre_a).normalized();
      best = std::max(best, std::acos(std::clamp(ray.dot(ray_a), -1.0, 1.0)));
    }
    if (best < options.min_parallax_rad) {
      res.status = TriangulationStatus::LowParallax;
      return res;
    }
  }
  res.status = TriangulationStatus::Ok;
  return res;
}

}  // namespace crvios::common
