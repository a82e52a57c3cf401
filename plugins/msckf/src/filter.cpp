#include "crvios/msckf/filter.hpp"

#include <crvios/core/time/cpu_clock.hpp>
#include <crvios/common/geometry/nullspace.hpp>
#include <crvios/core/geometry/so3.hpp>
#include <crvios/common/triangulation/inverse_depth.hpp>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <unordered_set>

namespace crvios::msckf {

using core::skew;
using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

namespace {

constexpr int kTh = 0, kP = 3, kV = 6, kBg = 9, kBa = 12;

Eigen::Isometry3d pose_of(const Eigen::Quaterniond& q, const Vector3d& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = p;
  return T;
}

void symmetrize(MatrixXd& P) { P = 0.5 * (P + P.transpose()).eval(); }

}  // namespace

Filter::Filter(FilterConfig config, StereoRig rig) : config_(config), rig_(std::move(rig)) {
  const OnlineCalibrationConfig& cal = config_.calibration;
  Eigen::Index next = kImuDim;
  if (cal.estimate_time_offset) td_index_ = static_cast<int>(next++);
  if (cal.estimate_extrinsics) {
    ext_index_[0] = static_cast<int>(next);
    next += 6;
    if (rig_.stereo) {
      ext_index_[1] = static_cast<int>(next);
      next += 6;
    }
  }
  clone0_ = next;
  t_d_ = cal.time_offset_s;
  g_w_ = Vector3d(0.0, 0.0, -config_.gravity);
  Qc_.setZero();
  Qc_.block<3, 3>(0, 0) = std::pow(config_.gyro_noise_density, 2) * Matrix3d::Identity();
  Qc_.block<3, 3>(3, 3) = std::pow(config_.accel_noise_density, 2) * Matrix3d::Identity();
  Qc_.block<3, 3>(6, 6) = std::pow(config_.gyro_random_walk, 2) * Matrix3d::Identity();
  Qc_.block<3, 3>(9, 9) = std::pow(config_.accel_random_walk, 2) * Matrix3d::Identity();
  // 95 % quantiles, enough for a stereo feature seen by every clone of the
  // largest window; chi2_threshold() computes beyond.
  chi2_table_.resize(4 * 41 + 1, 0.0);
  for (size_t dof = 1; dof < chi2_table_.size(); ++dof)
    chi2_table_[dof] = boost::math::quantile(boost::math::chi_squared_distribution<double>(static_cast<double>(dof)), 0.95);
}

double Filter::chi2_threshold(int dof) const {
  if (dof <= 0) return 0.0;
  if (static_cast<size_t>(dof) < chi2_table_.size()) return chi2_table_[static_cast<size_t>(dof)];
  return boost::math::quantile(boost::math::chi_squared_distribution<double>(dof), 0.95);
}

void Filter::initialize(const ImuState& state, const Eigen::Matrix<double, 15, 15>& P_imu,
                        const common::ImuMeasurement& last_imu) {
  imu_ = state;
  imu_.q_w_i.normalize();
  P_ = MatrixXd::Zero(clone0_, clone0_);
  P_.topLeftCorner<kImuDim, kImuDim>() = P_imu;
  const OnlineCalibrationConfig& cal = config_.calibration;
  if (td_index_ >= 0) P_(td_index_, td_index_) = cal.time_offset_std * cal.time_offset_std;
  for (int index : ext_index_) {
    if (index < 0) continue;
    P_.block<3, 3>(index, index) = std::pow(cal.extrinsic_rotation_std, 2) * Matrix3d::Identity();
    P_.block<3, 3>(index + 3, index + 3) = std::pow(cal.extrinsic_translation_std, 2) * Matrix3d::Identity();
  }
  symmetrize(P_);
  last_imu_ = last_imu;
  q_null_ = imu_.q_w_i;
  p_null_ = imu_.p_w_i;
  v_null_ = imu_.v_w_i;
  clones_.clear();
  features_.clear();
  recent_imu_.clear();
  initialized_ = true;
}

double Filter::yaw_variance() const {
  // R Exp(dtheta) = Exp(R dtheta) R: the world-frame error is R dtheta.
  const Vector3d e = imu_.q_w_i.toRotationMatrix().transpose() * Vector3d::UnitZ();
  return e.dot(P_.block<3, 3>(kTh, kTh) * e);
}

void Filter::add_imu(const common::ImuMeasurement& m) {
  if (!initialized_) return;
  if (td_index_ >= 0 || t_d_ != 0.0) {
    recent_imu_.push_back(m);
    while (!recent_imu_.empty() && recent_imu_.front().t_ns < m.t_ns - 200'000'000) recent_imu_.pop_front();
  }
  if (m.t_ns <= imu_.t_ns) {
    last_imu_ = m;
    return;
  }
  // The rate at the state time lies between the held sample and this one.
  const common::ImuMeasurement start = common::interpolate(last_imu_, m, imu_.t_ns);
  propagate_step(start, m);
  last_imu_ = m;
  if (td_index_ >= 0 || t_d_ != 0.0) {
    for (size_t k = clones_.size(); k-- > 0;)
      if (clones_[k].extrapolated && clones_[k].extrapolated->t_image_ns <= m.t_ns) refine_clone(k);
  }
}

void Filter::propagate_step(const common::ImuMeasurement& m0, const common::ImuMeasurement& m1) {
  const double dt = 1e-9 * static_cast<double>(m1.t_ns - imu_.t_ns);
  if (!(dt > 0.0)) return;
  const Vector3d w0 = m0.gyro - imu_.b_g, w1 = m1.gyro - imu_.b_g;
  const Vector3d a0 = m0.accel - imu_.b_a, a1 = m1.accel - imu_.b_a;
  const Matrix3d R0 = imu_.q_w_i.toRotationMatrix();
  common::ImuKinematics k0{imu_.q_w_i, imu_.p_w_i, imu_.v_w_i};
  const common::ImuKinematics k1 = common::integrate_imu(k0, w0, a0, w1, a1, dt, g_w_);

  const Vector3d w_mid = 0.5 * (w0 + w1), a_mid = 0.5 * (a0 + a1);
  Eigen::Matrix<double, 15, 15> F = Eigen::Matrix<double, 15, 15>::Zero();
  F.block<3, 3>(kTh, kTh) = -skew(w_mid);
  F.block<3, 3>(kTh, kBg) = -Matrix3d::Identity();
  F.block<3, 3>(kP, kV) = Matrix3d::Identity();
  F.block<3, 3>(kV, kTh) = -R0 * skew(a_mid);
  F.block<3, 3>(kV, kBa) = -R0;
  Eigen::Matrix<double, 15, 12> G = Eigen::Matrix<double, 15, 12>::Zero();
  G.block<3, 3>(kTh, 0) = -Matrix3d::Identity();
  G.block<3, 3>(kV, 3) = -R0;
  G.block<3, 3>(kBg, 6) = Matrix3d::Identity();
  G.block<3, 3>(kBa, 9) = Matrix3d::Identity();

  // Third-order series of expm(F dt), as msckf_vio; the higher terms are
  // below the noise at 200 Hz.
  const Eigen::Matrix<double, 15, 15> Fdt = F * dt;
  const Eigen::Matrix<double, 15, 15> Fdt2 = Fdt * Fdt;
  Eigen::Matrix<double, 15, 15> Phi =
      Eigen::Matrix<double, 15, 15>::Identity() + Fdt + 0.5 * Fdt2 + (1.0 / 6.0) * Fdt2 * Fdt;

  // Observability constraint: Phi must map the unobservable yaw direction at
  // the previous null-space estimate, N = [R^T g; -[p]x g; -[v]x g; 0; 0],
  // onto the same direction at the new estimate.
  const Matrix3d R_null = q_null_.toRotationMatrix();
  const Matrix3d R1 = k1.q_w_i.toRotationMatrix();
  Phi.block<3, 3>(kTh, kTh) = R1.transpose() * R_null;
  const Vector3d u = R_null.transpose() * g_w_;
  const double uu = u.squaredNorm();
  {
    Matrix3d A = Phi.block<3, 3>(kV, kTh);
    const Vector3d w = skew(v_null_ - k1.v_w_i) * g_w_;
    A -= (A * u - w) * u.transpose() / uu;
    Phi.block<3, 3>(kV, kTh) = A;
  }
  {
    Matrix3d A = Phi.block<3, 3>(kP, kTh);
    const Vector3d w = skew(dt * v_null_ + p_null_ - k1.p_w_i) * g_w_;
    A -= (A * u - w) * u.transpose() / uu;
    Phi.block<3, 3>(kP, kTh) = A;
  }

  const Eigen::Matrix<double, 15, 15> Qd = Phi * G * Qc_ * G.transpose() * Phi.transpose() * dt;
  const Eigen::Index n = P_.rows();
  P_.topLeftCorner<15, 15>() = Phi * P_.topLeftCorner<15, 15>() * Phi.transpose() + Qd;
  if (n > kImuDim) {
    P_.topRightCorner(kImuDim, n - kImuDim) = Phi * P_.topRightCorner(kImuDim, n - kImuDim);
    P_.bottomLeftCorner(n - kImuDim, kImuDim) = P_.topRightCorner(kImuDim, n - kImuDim).transpose();
  }
  P_.topLeftCorner<15, 15>() = 0.5 * (P_.topLeftCorner<15, 15>() + P_.topLeftCorner<15, 15>().transpose()).eval();

  imu_.q_w_i = k1.q_w_i;
  imu_.p_w_i = k1.p_w_i;
  imu_.v_w_i = k1.v_w_i;
  imu_.t_ns = m1.t_ns;
  q_null_ = k1.q_w_i;
  p_null_ = k1.p_w_i;
  v_null_ = k1.v_w_i;
}

void Filter::augment(uint64_t clone_id, int64_t t_ns) {
  const Eigen::Index n = P_.rows();
  if (td_index_ < 0 && t_d_ == 0.0) {
    // The clone is the IMU pose itself, so its Jacobian wrt the state selects
    // the first six error components.
    MatrixXd P(n + kCloneDim, n + kCloneDim);
    P.topLeftCorner(n, n) = P_;
    P.block(n, 0, kCloneDim, n) = P_.topRows(kCloneDim);
    P.block(0, n, n, kCloneDim) = P_.leftCols(kCloneDim);
    P.block<kCloneDim, kCloneDim>(n, n) = P_.topLeftCorner<kCloneDim, kCloneDim>();
    P_.swap(P);
    clones_.push_back(Clone{clone_id, t_ns, imu_.q_w_i, imu_.p_w_i, q_null_, p_null_, std::nullopt});
    return;
  }
  // The image was taken at IMU time t_ns + t_d: the clone is the IMU pose
  // shifted from the state time by dt, and depends on t_d through dt.
  const double dt = 1e-9 * static_cast<double>(t_ns - imu_.t_ns) + t_d_;
  // The rates over the shift, averaged: one sample's noise and vibration in
  // the t_d column would bias t_d toward zero (errors in the regressor).
  const int64_t t_image = imu_.t_ns + static_cast<int64_t>(std::llround(dt * 1e9));
  const auto [gyro, accel] = mean_imu(std::min(t_image, imu_.t_ns), std::max(t_image, imu_.t_ns));
  const Vector3d w = gyro - imu_.b_g, a = accel - imu_.b_a;
  const ShiftedPose s = shift_pose(imu_, w, a, g_w_, dt);
  common::NavState null_state = imu_;
  null_state.q_w_i = q_null_;
  null_state.p_w_i = p_null_;
  null_state.v_w_i = v_null_;
  const ShiftedPose s_null = shift_pose(null_state, w, a, g_w_, dt);
  MatrixXd JP = s.J_imu * P_.topRows(kImuDim);  // 6 x n
  if (td_index_ >= 0) JP += s.J_dt * P_.row(td_index_);
  Eigen::Matrix<double, 6, 6> JPJ = JP.leftCols(kImuDim) * s.J_imu.transpose();
  if (td_index_ >= 0) JPJ += JP.col(td_index_) * s.J_dt.transpose();
  MatrixXd P(n + kCloneDim, n + kCloneDim);
  P.topLeftCorner(n, n) = P_;
  P.block(n, 0, kCloneDim, n) = JP;
  P.block(0, n, n, kCloneDim) = JP.transpose();
  P.block<kCloneDim, kCloneDim>(n, n) = 0.5 * (JPJ + JPJ.transpose());
  P_.swap(P);
  clones_.push_back(Clone{clone_id, t_ns, s.q_w_i, s.p_w_i, s_null.q_w_i, s_null.p_w_i, std::nullopt});
  // Ahead of the newest sample (t_d > 0; the host gives IMU only up to the
  // frame's stamp): the rates were extrapolated from the past ones, which
  // lag the motion and pull t_d toward zero. The pose stays on time; the
  // clone is refined when the samples arrive.
  if (t_image > imu_.t_ns)
    clones_.back().extrapolated = Extrapolation{imu_, null_state, last_imu_, t_image, s.q_w_i, s.p_w_i};
}

void Filter::refine_clone(size_t slot) {
  Clone& c = clones_[slot];
  const Extrapolation& e = *c.extrapolated;
  const common::ImuKinematics f = integrate_shift(e.from, e.held, recent_imu_, e.t_image_ns, g_w_);
  const common::ImuKinematics f_null = integrate_shift(e.null_from, e.held, recent_imu_, e.t_image_ns, g_w_);
  // The clone as augment would have made it with these samples, and the
  // updates since applied on top: R_f R_e^T R_c = R_f Exp(dtheta) for
  // R_c = R_e Exp(dtheta). The covariance and the t_d column stay: the
  // column at the rates of the samples at the image time converged more
  // slowly (one sample's noise in the regressor, as augment avoids), see
  // experiments/msckf-online-calibration.
  c.q_w_i = (f.q_w_i * e.q_w_i.conjugate() * c.q_w_i).normalized();
  c.p_w_i += f.p_w_i - e.p_w_i;
  c.q_null = f_null.q_w_i;
  c.p_null = f_null.p_w_i;
  c.extrapolated.reset();
}

std::pair<Vector3d, Vector3d> Filter::mean_imu(int64_t t0_ns, int64_t t1_ns) const {
  constexpr int64_t kMargin = 10'000'000;
  int64_t lo = t0_ns - kMargin, hi = t1_ns + kMargin;
  // No samples after the state yet (an image later than its stamp): the
  // window reaches as far back instead, so that it averages as many samples.
  if (hi > imu_.t_ns) {
    lo -= hi - imu_.t_ns;
    hi = imu_.t_ns;
  }
  Vector3d gyro = Vector3d::Zero(), accel = Vector3d::Zero();
  int n = 0;
  for (const common::ImuMeasurement& m : recent_imu_) {
    if (m.t_ns < lo || m.t_ns > hi) continue;
    gyro += m.gyro;
    accel += m.accel;
    ++n;
  }
  if (n == 0) return {last_imu_.gyro, last_imu_.accel};
  return {gyro / n, accel / n};
}

int Filter::clone_slot(uint64_t id) const {
  for (size_t k = 0; k < clones_.size(); ++k)
    if (clones_[k].id == id) return static_cast<int>(k);
  return -1;
}

bool Filter::triangulate(Feature& f, int* iterations) {
  if (f.obs.empty()) return false;
  const int anchor_slot = clone_slot(f.obs.begin()->first);
  if (anchor_slot < 0) return false;
  const Clone& anchor = clones_[static_cast<size_t>(anchor_slot)];
  const Eigen::Isometry3d T_w_a = pose_of(anchor.q_w_i, anchor.p_w_i) * rig_.T_i_c0;
  std::vector<common::BearingObservation> obs;
  obs.reserve(2 * f.obs.size());
  for (const auto& [cid, ob] : f.obs) {
    const int slot = clone_slot(cid);
    if (slot < 0) continue;
    const Clone& c = clones_[static_cast<size_t>(slot)];
    const Eigen::Isometry3d T_w_i = pose_of(c.q_w_i, c.p_w_i);
    const Eigen::Isometry3d T_c0_a = (T_w_i * rig_.T_i_c0).inverse() * T_w_a;
    obs.push_back({T_c0_a.linear(), T_c0_a.translation(), ob.n0});
    if (ob.stereo && rig_.stereo) {
      const Eigen::Isometry3d T_c1_a = (T_w_i * rig_.T_i_c1).inverse() * T_w_a;
      obs.push_back({T_c1_a.linear(), T_c1_a.translation(), ob.n1});
    }
  }
  common::TriangulationOptions opt;
  opt.max_iterations = config_.max_iterations;
  opt.min_depth = config_.min_depth;
  opt.max_depth = config_.max_depth;
  opt.max_rms_error = config_.max_rms_error_px / config_.focal_px;
  opt.min_parallax_rad = config_.min_parallax_deg * M_PI / 180.0;
  const common::TriangulationResult res = common::triangulate_inverse_depth(obs, opt);
  *iterations = std::max(*iterations, res.iterations);
  if (!res.ok()) return false;
  f.p_w = T_w_a * res.p_a;
  f.triangulated = true;
  return true;
}

bool Filter::feature_residual(const Feature& f, const std::vector<uint64_t>& clone_ids, FeatureResidual* out) const {
  int rows = 0;
  for (uint64_t cid : clone_ids) rows += (f.obs.at(cid).stereo && rig_.stereo) ? 4 : 2;
  const int calib = static_cast<int>(clone0_ - kImuDim);
  const int cols = calib + kCloneDim * static_cast<int>(clone_ids.size());
  if (rows <= 3) return false;
  MatrixXd Hx = MatrixXd::Zero(rows, cols);
  MatrixXd Hf(rows, 3);
  VectorXd r(rows);
  out->clone_slots.clear();
  int row = 0;
  for (size_t k = 0; k < clone_ids.size(); ++k) {
    const int slot = clone_slot(clone_ids[k]);
    if (slot < 0) return false;
    out->clone_slots.push_back(slot);
    const Clone& c = clones_[static_cast<size_t>(slot)];
    const Observation& ob = f.obs.at(clone_ids[k]);
    const Matrix3d R = c.q_w_i.toRotationMatrix();
    const Vector3d p_i = R.transpose() * (f.p_w - c.p_w_i);  // the feature in the IMU frame
    // Unobservable directions of this clone and the feature at the
    // null-space estimate: H [R^T g; [p_f - p]x g] must vanish (H_f = -H_p).
    Eigen::Matrix<double, 6, 1> u;
    u.head<3>() = c.q_null.toRotationMatrix().transpose() * g_w_;
    u.tail<3>() = skew(f.p_w - c.p_null) * g_w_;
    const int cams = (ob.stereo && rig_.stereo) ? 2 : 1;
    for (int cam = 0; cam < cams; ++cam) {
      const Eigen::Isometry3d& T_i_c = cam == 0 ? rig_.T_i_c0 : rig_.T_i_c1;
      const Matrix3d R_c_i = T_i_c.linear().transpose();
      const Vector3d p_c = R_c_i * (p_i - T_i_c.translation());
      if (!(p_c.z() > 1e-3)) return false;
      const double iz = 1.0 / p_c.z();
      const Eigen::Vector2d z_hat(p_c.x() * iz, p_c.y() * iz);
      Eigen::Matrix<double, 2, 3> Jp;
      Jp << iz, 0.0, -z_hat.x() * iz, 0.0, iz, -z_hat.y() * iz;
      Eigen::Matrix<double, 2, 6> A;
      A.leftCols<3>() = Jp * R_c_i * skew(p_i);
      A.rightCols<3>() = -Jp * R_c_i * R.transpose();
      A -= (A * u) * u.transpose() / u.squaredNorm();
      Hx.block<2, 6>(row, calib + kCloneDim * static_cast<int>(k)) = A;
      const int ext = ext_index_[cam];
      if (ext >= 0)
        Hx.block<2, 6>(row, ext - static_cast<int>(kImuDim)) = Jp * point_jacobian_extrinsics(p_c, R_c_i);
      Hf.block<2, 3>(row, 0) = -A.rightCols<3>();
      r.segment<2>(row) = (cam == 0 ? ob.n0 : ob.n1) - z_hat;
      row += 2;
    }
  }
  common::project_left_nullspace(Hf, Hx, r);
  out->H = std::move(Hx);
  out->r = std::move(r);
  return out->H.allFinite() && out->r.allFinite();
}

bool Filter::gate(const FeatureResidual& fr) const {
  const Eigen::Index m = fr.H.rows();
  std::vector<Eigen::Index> index;
  index.reserve(static_cast<size_t>(fr.H.cols()));
  for (Eigen::Index i = kImuDim; i < clone0_; ++i) index.push_back(i);
  for (int slot : fr.clone_slots)
    for (int j = 0; j < kCloneDim; ++j) index.push_back(clone0_ + kCloneDim * slot + j);
  const MatrixXd P_sub = P_(index, index);
  MatrixXd S = fr.H * P_sub * fr.H.transpose();
  S.diagonal().array() += config_.feature_noise * config_.feature_noise;
  const double gamma = fr.r.dot(S.ldlt().solve(fr.r));
  return std::isfinite(gamma) && gamma < config_.chi2_scale * chi2_threshold(static_cast<int>(m));
}

bool Filter::apply_update(const std::vector<FeatureResidual>& residuals, UpdateReport* report) {
  Eigen::Index m = 0;
  for (const FeatureResidual& fr : residuals) m += fr.H.rows();
  report->rows = static_cast<int>(m);
  if (m == 0) return false;
  const Eigen::Index n = P_.rows();
  const Eigen::Index nc = n - kImuDim;  // the residuals touch only the calibration and the clones
  const Eigen::Index calib = clone0_ - kImuDim;
  const double var = config_.feature_noise * config_.feature_noise;
  VectorXd dx;
  if (m > nc) {
    // A tall system: its information is H^T H and H^T r (the noise is
    // isotropic). Accumulating them feature by feature over the clones each
    // feature sees costs far less than stacking the rows and compressing
    // them by QR, and the correction then costs O(nc^2 n) (see
    // normal_equations_update).
    MatrixXd A = MatrixXd::Zero(nc, nc);
    VectorXd b = VectorXd::Zero(nc);
    for (const FeatureResidual& fr : residuals) {
      const MatrixXd HtH = fr.H.transpose() * fr.H;
      const VectorXd Htr = fr.H.transpose() * fr.r;
      const size_t K = fr.clone_slots.size();
      if (calib > 0) {
        A.topLeftCorner(calib, calib) += HtH.topLeftCorner(calib, calib);
        b.head(calib) += Htr.head(calib);
      }
      for (size_t a = 0; a < K; ++a) {
        const Eigen::Index ra = calib + kCloneDim * fr.clone_slots[a], ha = calib + kCloneDim * static_cast<Eigen::Index>(a);
        b.segment<kCloneDim>(ra) += Htr.segment<kCloneDim>(ha);
        if (calib > 0) {
          A.block(0, ra, calib, kCloneDim) += HtH.block(0, ha, calib, kCloneDim);
          A.block(ra, 0, kCloneDim, calib) += HtH.block(ha, 0, kCloneDim, calib);
        }
        for (size_t c = 0; c < K; ++c) {
          const Eigen::Index rc = calib + kCloneDim * fr.clone_slots[c], hc = calib + kCloneDim * static_cast<Eigen::Index>(c);
          A.block<kCloneDim, kCloneDim>(ra, rc) += HtH.block<kCloneDim, kCloneDim>(ha, hc);
        }
      }
    }
    A /= var;
    b /= var;
    if (!common::normal_equations_update(P_, kImuDim, A, b, &dx)) {
      report->update_refused = true;
      return false;
    }
  } else {
    MatrixXd H = MatrixXd::Zero(m, nc);
    VectorXd r(m);
    Eigen::Index row = 0;
    for (const FeatureResidual& fr : residuals) {
      const Eigen::Index h = fr.H.rows();
      if (calib > 0) H.block(row, 0, h, calib) = fr.H.leftCols(calib);
      for (size_t k = 0; k < fr.clone_slots.size(); ++k)
        H.block(row, calib + kCloneDim * fr.clone_slots[k], h, kCloneDim) =
            fr.H.block(0, calib + kCloneDim * static_cast<Eigen::Index>(k), h, kCloneDim);
      r.segment(row, h) = fr.r;
      row += h;
    }
    // Few rows: the usual gain through the m x m innovation covariance.
    const MatrixXd HP = H * P_.bottomRows(nc);  // H P with the zero IMU columns of H left out
    MatrixXd S = HP.rightCols(nc) * H.transpose();
    S.diagonal().array() += var;
    const Eigen::LDLT<MatrixXd> ldlt(S);
    if (ldlt.info() != Eigen::Success) {
      report->update_refused = true;
      return false;
    }
    const MatrixXd Kt = ldlt.solve(HP);  // K^T = S^-1 H P
    dx = Kt.transpose() * r;
    MatrixXd P_new = P_ - Kt.transpose() * HP;
    symmetrize(P_new);
    if (!dx.allFinite() || !P_new.allFinite() || (P_new.diagonal().array() < 0.0).any()) {
      report->update_refused = true;
      return false;
    }
    P_.swap(P_new);
  }
  imu_.q_w_i = (imu_.q_w_i * core::exp_quat(dx.segment<3>(kTh))).normalized();
  imu_.p_w_i += dx.segment<3>(kP);
  imu_.v_w_i += dx.segment<3>(kV);
  imu_.b_g += dx.segment<3>(kBg);
  imu_.b_a += dx.segment<3>(kBa);
  apply_calibration_correction(dx);
  for (size_t k = 0; k < clones_.size(); ++k) {
    const Eigen::Index o = clone0_ + kCloneDim * static_cast<Eigen::Index>(k);
    clones_[k].q_w_i = (clones_[k].q_w_i * core::exp_quat(dx.segment<3>(o))).normalized();
    clones_[k].p_w_i += dx.segment<3>(o + 3);
  }
  return true;
}

void Filter::apply_calibration_correction(const VectorXd& dx) {
  if (td_index_ >= 0) t_d_ += dx(td_index_);
  if (ext_index_[0] >= 0) rig_.T_i_c0 = correct_extrinsics(rig_.T_i_c0, dx.segment<6>(ext_index_[0]));
  if (ext_index_[1] >= 0) rig_.T_i_c1 = correct_extrinsics(rig_.T_i_c1, dx.segment<6>(ext_index_[1]));
}

void Filter::use_lost_features(const std::vector<FeatureMeasurement>& current, std::vector<FeatureResidual>* out,
                               UpdateReport* report) {
  std::unordered_set<uint64_t> alive;
  alive.reserve(current.size() * 2);
  for (const FeatureMeasurement& m : current) alive.insert(m.id);
  for (auto it = features_.begin(); it != features_.end();) {
    if (alive.count(it->first)) {
      ++it;
      continue;
    }
    ++report->features_lost;
    Feature& f = it->second;
    if (static_cast<int>(f.obs.size()) >= config_.min_track_length) {
      if (!f.triangulated && !triangulate(f, &report->max_iterations_used)) {
        ++report->rejected_triangulation;
      } else {
        std::vector<uint64_t> ids;
        for (const auto& kv : f.obs) ids.push_back(kv.first);
        FeatureResidual fr;
        if (!feature_residual(f, ids, &fr)) {
          ++report->rejected_triangulation;
        } else if (!gate(fr)) {
          ++report->rejected_chi2;
        } else {
          out->push_back(std::move(fr));
          ++report->features_used;
        }
      }
    }
    it = features_.erase(it);
  }
}

std::vector<size_t> Filter::redundant_clones() const {
  // S-MSCKF: compare the third-newest clone with the fourth-newest (the key);
  // if it barely moved it adds nothing, so drop it, otherwise drop the oldest.
  std::vector<size_t> out;
  const size_t n = clones_.size();
  if (n < 5) return {0, 1};
  const size_t key = n - 4;
  size_t newer = key + 1, older = 0;
  const Matrix3d R_key = clones_[key].q_w_i.toRotationMatrix();
  for (int k = 0; k < 2; ++k) {
    const Clone& c = clones_[newer];
    const double angle = core::log_so3(R_key.transpose() * c.q_w_i.toRotationMatrix()).norm();
    const double distance = (c.p_w_i - clones_[key].p_w_i).norm();
    if (angle < config_.prune_angle_rad && distance < config_.prune_distance_m && newer < n - 1) {
      out.push_back(newer++);
    } else {
      out.push_back(older++);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

void Filter::prune_clones(std::vector<FeatureResidual>* out, UpdateReport* report) {
  const std::vector<size_t> slots = redundant_clones();
  std::vector<uint64_t> ids;
  for (size_t s : slots) ids.push_back(clones_[s].id);
  for (auto it = features_.begin(); it != features_.end();) {
    Feature& f = it->second;
    std::vector<uint64_t> involved;
    for (uint64_t id : ids)
      if (f.obs.count(id)) involved.push_back(id);
    if (involved.size() >= 2) {
      if (f.triangulated || triangulate(f, &report->max_iterations_used)) {
        FeatureResidual fr;
        if (feature_residual(f, involved, &fr)) {
          if (gate(fr)) {
            out->push_back(std::move(fr));
            ++report->features_used;
          } else {
            ++report->rejected_chi2;
          }
        }
      } else {
        ++report->rejected_triangulation;
      }
    }
    for (uint64_t id : involved) f.obs.erase(id);
    it = f.obs.empty() ? features_.erase(it) : std::next(it);
  }
  pending_removal_ = slots;
}

void Filter::remove_clones(const std::vector<size_t>& slots) {
  if (slots.empty()) return;
  const Eigen::Index n = P_.rows();
  std::vector<Eigen::Index> keep;
  keep.reserve(static_cast<size_t>(n));
  for (Eigen::Index i = 0; i < clone0_; ++i) keep.push_back(i);
  for (size_t k = 0; k < clones_.size(); ++k) {
    if (std::find(slots.begin(), slots.end(), k) != slots.end()) continue;
    for (int j = 0; j < kCloneDim; ++j) keep.push_back(clone0_ + kCloneDim * static_cast<Eigen::Index>(k) + j);
  }
  MatrixXd P = P_(keep, keep);
  P_.swap(P);
  std::vector<Clone> kept;
  for (size_t k = 0; k < clones_.size(); ++k)
    if (std::find(slots.begin(), slots.end(), k) == slots.end()) kept.push_back(clones_[k]);
  clones_.swap(kept);
}

UpdateReport Filter::process_frame(int64_t t_ns, const std::vector<FeatureMeasurement>& features) {
  UpdateReport report;
  report.features_in_frame = static_cast<int>(features.size());
  if (!initialized_) return report;
  const int64_t t0 = core::thread_cpu_ns();
  if (t_ns > imu_.t_ns) {
    // No sample after the frame yet: hold the latest one.
    common::ImuMeasurement m0 = last_imu_, m1 = last_imu_;
    m0.t_ns = imu_.t_ns;
    m1.t_ns = t_ns;
    propagate_step(m0, m1);
  }
  const uint64_t clone_id = next_clone_id_++;
  augment(clone_id, t_ns);
  const int64_t t1 = core::thread_cpu_ns();
  for (const FeatureMeasurement& m : features) {
    if (!m.n0.allFinite()) continue;
    const bool stereo = m.stereo && rig_.stereo && m.n1.allFinite();
    features_[m.id].obs[clone_id] = Observation{m.n0, stereo ? m.n1 : Eigen::Vector2d::Zero(), stereo};
  }
  std::vector<FeatureResidual> residuals;
  use_lost_features(features, &residuals, &report);
  pending_removal_.clear();
  const int64_t t2 = core::thread_cpu_ns();
  if (static_cast<int>(clones_.size()) >= config_.window_size) prune_clones(&residuals, &report);
  const int64_t t3 = core::thread_cpu_ns();
  report.update_applied = apply_update(residuals, &report);
  const int64_t t4 = core::thread_cpu_ns();
  remove_clones(pending_removal_);
  pending_removal_.clear();
  report.clones = clone_count();
  report.propagation_ns = t1 - t0;
  report.features_ns = t2 - t1;
  report.pruning_ns = (t3 - t2) + (core::thread_cpu_ns() - t4);
  report.update_ns = t4 - t3;
  return report;
}

}  // namespace crvios::msckf
