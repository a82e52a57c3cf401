#include "crvios/optimization/marginalization.hpp"

#include "crvios/optimization/pose_manifold.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace crvios::optimization {

namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Eigenvalues kept by the thresholds of MarginalizationOptions.
Eigen::Array<bool, Eigen::Dynamic, 1> significant(const Eigen::VectorXd& eigenvalues,
                                                  const MarginalizationOptions& options) {
  const double largest = eigenvalues.size() > 0 ? eigenvalues.maxCoeff() : 0.0;
  const double threshold = std::max(options.min_eigenvalue, options.relative_eigenvalue * largest);
  return eigenvalues.array() > threshold;
}

/// Triggs' correction of a whitened residual and its Jacobian for a robust
/// loss rho(|r|^2): afterwards 1/2 |r|^2 has the robust gradient rho' J^T r
/// and a Gauss-Newton Hessian that includes rho'' where it is positive.
void apply_loss(const ceres::LossFunction& loss, Eigen::VectorXd& r, std::vector<Eigen::MatrixXd>& J) {
  const double s = r.squaredNorm();
  double rho[3];
  loss.Evaluate(s, rho);
  const double sqrt_rho1 = std::sqrt(rho[1]);
  double residual_scaling = sqrt_rho1;
  double alpha_over_s = 0.0;
  if (s > 0.0 && rho[2] > 0.0) {
    const double alpha = 1.0 - std::sqrt(1.0 + 2.0 * s * rho[2] / rho[1]);
    residual_scaling = sqrt_rho1 / (1.0 - alpha);
    alpha_over_s = alpha / s;
  }
  for (Eigen::MatrixXd& Jk : J) Jk = sqrt_rho1 * (Jk - alpha_over_s * r * (r.transpose() * Jk));
  r *= residual_scaling;
}

}  // namespace

MarginalizationPrior::MarginalizationPrior(std::vector<Block> blocks, Eigen::MatrixXd J0, Eigen::VectorXd r0)
    : blocks_(std::move(blocks)), J0_(std::move(J0)), r0_(std::move(r0)) {
  int offset = 0;
  for (const Block& b : blocks_) {
    offsets_.push_back(offset);
    offset += b.tangent_size;
    mutable_parameter_block_sizes()->push_back(b.size);
  }
  if (offset != J0_.cols() || J0_.rows() != r0_.size() || r0_.size() == 0) {
    throw std::invalid_argument("MarginalizationPrior: J0 is " + std::to_string(J0_.rows()) + "x" +
                                std::to_string(J0_.cols()) + " for " + std::to_string(offset) +
                                " tangent dims and " + std::to_string(r0_.size()) + " residuals");
  }
  set_num_residuals(static_cast<int>(r0_.size()));
}

std::vector<double*> MarginalizationPrior::parameter_blocks() const {
  std::vector<double*> out;
  for (const Block& b : blocks_) out.push_back(b.address);
  return out;
}

bool MarginalizationPrior::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::VectorXd dx(J0_.cols());
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    if (b.pose) {
      pose_minus(parameters[k], b.x0.data(), dx.data() + offsets_[k]);
    } else {
      for (int i = 0; i < b.size; ++i) dx[offsets_[k] + i] = parameters[k][i] - b.x0[i];
    }
  }
  Eigen::Map<Eigen::VectorXd>(residuals, r0_.size()) = r0_ + J0_ * dx;
  if (jacobians == nullptr) return true;
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    if (jacobians[k] == nullptr) continue;
    const Block& b = blocks_[k];
    const auto J0_k = J0_.middleCols(offsets_[k], b.tangent_size);
    if (b.pose) {
      write_lifted_pose_jacobian(J0_k * pose_minus_jacobian(parameters[k], b.x0.data()), jacobians[k]);
    } else {
      Eigen::Map<RowMajorMatrix>(jacobians[k], J0_.rows(), b.size) = J0_k;
    }
  }
  return true;
}

Marginalizer::Marginalizer(MarginalizationOptions options) : options_(options) {}

void Marginalizer::set_pose_block(double* values) {
  const auto it = blocks_.find(values);
  if (it != blocks_.end() && !it->second.pose) {
    throw std::logic_error("Marginalizer::set_pose_block: block already used as Euclidean");
  }
  pose_blocks_.insert(values);
}

void Marginalizer::marginalize_block(double* values) { marginalized_.insert(values); }

Marginalizer::BlockInfo& Marginalizer::block(double* values, int size) {
  auto it = blocks_.find(values);
  if (it == blocks_.end()) {
    const bool pose = pose_blocks_.count(values) != 0;
    if (pose && size != kPoseSize) {
      throw std::invalid_argument("Marginalizer: a pose block has size " + std::to_string(size));
    }
    it = blocks_.emplace(values, BlockInfo{size, pose, std::vector<double>(values, values + size)}).first;
    block_order_.push_back(values);
  } else if (it->second.size != size) {
    throw std::invalid_argument("Marginalizer: block seen with sizes " + std::to_string(it->second.size) +
                                " and " + std::to_string(size));
  }
  return it->second;
}

bool Marginalizer::add_residual(const ceres::CostFunction& cost, const ceres::LossFunction* loss,
                                const std::vector<double*>& blocks) {
  const std::vector<int32_t>& sizes = cost.parameter_block_sizes();
  if (sizes.size() != blocks.size()) {
    throw std::invalid_argument("Marginalizer::add_residual: " + std::to_string(blocks.size()) +
                                " blocks for a cost function of " + std::to_string(sizes.size()));
  }
  const int m = cost.num_residuals();
  std::vector<RowMajorMatrix> ambient(blocks.size());
  std::vector<double*> jacobian_ptrs(blocks.size());
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    ambient[k].resize(m, sizes[k]);
    jacobian_ptrs[k] = ambient[k].data();
  }
  Linearized lin;
  lin.r.resize(m);
  std::vector<const double*> params(blocks.begin(), blocks.end());
  if (!cost.Evaluate(params.data(), lin.r.data(), jacobian_ptrs.data()) || !lin.r.allFinite()) return false;

  lin.blocks = blocks;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    const BlockInfo& info = block(blocks[k], sizes[k]);
    // Lifted convention: the tangent Jacobian is the first 6 columns.
    lin.J.push_back(info.pose ? Eigen::MatrixXd(ambient[k].leftCols(kPoseTangentSize)) : Eigen::MatrixXd(ambient[k]));
    if (!lin.J.back().allFinite()) return false;
  }
  if (loss != nullptr) apply_loss(*loss, lin.r, lin.J);
  residuals_.push_back(std::move(lin));
  return true;
}

bool Marginalizer::add_kept_residual(const ceres::CostFunction& cost, const ceres::LossFunction* loss,
                                     const std::vector<double*>& blocks) {
  if (!add_residual(cost, loss, blocks)) return false;
  residuals_.back().kept_only = true;
  return true;
}

std::unique_ptr<MarginalizationPrior> Marginalizer::marginalize() const {
  if (marginalized_.empty()) throw std::logic_error("Marginalizer::marginalize: no block to marginalize");
  for (const Linearized& lin : residuals_) {
    const bool touches = std::any_of(lin.blocks.begin(), lin.blocks.end(), [&](double* b) { return marginalized(b); });
    if (!touches && !lin.kept_only) throw std::logic_error("Marginalizer::marginalize: a residual touches no marginalized block");
  }
  // Two stages, one result: the marginalized blocks that share no residual
  // with one another (the landmarks anchored in a leaving frame, its
  // speed-and-bias block) have a block-diagonal Hessian and are eliminated
  // first, block by block; the rest (the leaving pose) then by one
  // pseudo-inverse. The Schur complement is the same as eliminating all at
  // once (exactly, where the blocks are invertible), at a fraction of the
  // cost: the eigen-decomposition is of a few dimensions instead of
  // tens or hundreds.
  std::unordered_map<double*, std::vector<std::size_t>> residuals_of;
  for (std::size_t k = 0; k < residuals_.size(); ++k)
    for (double* b : residuals_[k].blocks) residuals_of[b].push_back(k);
  auto tangent_of = [&](double* b) { return blocks_.at(b).pose ? kPoseTangentSize : blocks_.at(b).size; };
  std::vector<double*> by_size;
  for (double* b : block_order_)
    if (marginalized(b)) by_size.push_back(b);
  std::stable_sort(by_size.begin(), by_size.end(), [&](double* a, double* b) { return tangent_of(a) < tangent_of(b); });
  std::unordered_set<double*> stage1;
  for (double* b : by_size) {
    bool alone = true;
    for (std::size_t k : residuals_of[b])
      for (double* other : residuals_[k].blocks) alone = alone && (other == b || stage1.count(other) == 0);
    if (alone) stage1.insert(b);
  }

  // Layout: [stage-1 | other marginalized | kept], each in first-seen order.
  std::unordered_map<double*, int> offset;
  std::vector<std::pair<int, int>> stage1_ranges;  // (offset, size)
  int total = 0;
  for (double* b : block_order_) {
    if (!stage1.count(b)) continue;
    offset[b] = total;
    stage1_ranges.emplace_back(total, tangent_of(b));
    total += tangent_of(b);
  }
  const int m1 = total;
  for (double* b : block_order_) {
    if (!marginalized(b) || stage1.count(b)) continue;
    offset[b] = total;
    total += tangent_of(b);
  }
  const int m = total;
  std::vector<MarginalizationPrior::Block> kept;
  for (double* b : block_order_) {
    if (marginalized(b)) continue;
    const BlockInfo& info = blocks_.at(b);
    offset[b] = total;
    total += tangent_of(b);
    kept.push_back({b, info.size, tangent_of(b), info.pose, info.x0});
  }
  const int n = total - m;
  if (n == 0) return nullptr;

  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(total, total);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(total);
  for (const Linearized& lin : residuals_) {
    for (std::size_t a = 0; a < lin.blocks.size(); ++a) {
      const int oa = offset.at(lin.blocks[a]);
      const Eigen::MatrixXd& Ja = lin.J[a];
      g.segment(oa, Ja.cols()) += Ja.transpose() * lin.r;
      for (std::size_t c = 0; c < lin.blocks.size(); ++c) {
        const Eigen::MatrixXd& Jc = lin.J[c];
        H.block(oa, offset.at(lin.blocks[c]), Ja.cols(), Jc.cols()) += Ja.transpose() * Jc;
      }
    }
  }

  // Stage 1: H_RR -= H_R1 P H_1R, g_R -= H_R1 P g_1 with P the block-diagonal
  // pseudo-inverse of H_11 (R = everything after the stage-1 blocks).
  const int r_size = total - m1;
  Eigen::MatrixXd H_rr = H.bottomRightCorner(r_size, r_size);
  Eigen::VectorXd g_r = g.tail(r_size);
  if (m1 > 0) {
    Eigen::MatrixXd H_r1_P(r_size, m1);
    Eigen::VectorXd P_g1(m1);
    for (const auto& [o, size] : stage1_ranges) {
      const Eigen::MatrixXd H_bb = 0.5 * (H.block(o, o, size, size) + H.block(o, o, size, size).transpose());
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H_bb);
      const auto keep = significant(eig.eigenvalues(), options_);
      const Eigen::VectorXd inv = keep.select(eig.eigenvalues().cwiseInverse(), 0.0);
      const Eigen::MatrixXd P = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
      H_r1_P.middleCols(o, size) = H.block(m1, o, r_size, size) * P;
      P_g1.segment(o, size) = P * g.segment(o, size);
    }
    H_rr -= H_r1_P * H.block(0, m1, m1, r_size);
    g_r -= H.block(m1, 0, r_size, m1) * P_g1;
  }

  // Stage 2: the other marginalized blocks, by one pseudo-inverse.
  const int m2 = m - m1;
  Eigen::MatrixXd H_prior = H_rr.bottomRightCorner(n, n);
  Eigen::VectorXd g_prior = g_r.tail(n);
  if (m2 > 0) {
    const Eigen::MatrixXd H_mm = 0.5 * (H_rr.topLeftCorner(m2, m2) + H_rr.topLeftCorner(m2, m2).transpose());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H_mm);
    const auto keep = significant(eig.eigenvalues(), options_);
    const Eigen::VectorXd inv = keep.select(eig.eigenvalues().cwiseInverse(), 0.0);
    const Eigen::MatrixXd H_mm_pinv = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
    const Eigen::MatrixXd H_nm = H_rr.bottomLeftCorner(n, m2);
    H_prior -= H_nm * H_mm_pinv * H_nm.transpose();
    g_prior -= H_nm * (H_mm_pinv * g_r.head(m2));
  }
  H_prior = 0.5 * (H_prior + H_prior.transpose()).eval();

  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H_prior);
  const auto keep = significant(eig.eigenvalues(), options_);
  const int rank = static_cast<int>(keep.count());
  if (rank == 0) return nullptr;
  Eigen::MatrixXd J0(rank, n);
  Eigen::VectorXd r0(rank);
  int row = 0;
  for (int i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    const double s = std::sqrt(eig.eigenvalues()[i]);
    J0.row(row) = s * eig.eigenvectors().col(i).transpose();
    r0[row] = eig.eigenvectors().col(i).dot(g_prior) / s;
    ++row;
  }
  return std::make_unique<MarginalizationPrior>(std::move(kept), std::move(J0), std::move(r0));
}

}  // namespace crvios::optimization
