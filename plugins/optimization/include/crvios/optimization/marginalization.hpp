// Marginalization prior: Schur complement of the marginalized states, kept
// as a linear prior on the remaining ones with a fixed linearization point.
//
// Use (one marginalization step of a sliding window):
//   Marginalizer m;
//   m.set_pose_block(pose_k) ...            // blocks on pose_manifold.hpp
//   m.marginalize_block(pose_0); ...        // what leaves the window
//   m.add_residual(cost, loss, {blocks});   // every residual touching them,
//                                           // the previous prior included
//   std::unique_ptr<MarginalizationPrior> prior = m.marginalize();
//   problem.AddResidualBlock(prior.release() (or keep ownership), nullptr,
//                            <the new addresses of prior->parameter_blocks()>);
//
// Math. add_residual evaluates the residual r and tangent Jacobians J of a
// block at the current values (the linearization point x0, copied when a
// block is first seen), applies the robust loss by Triggs' correction (the
// same second-order-consistent rescaling Ceres applies: J^T r becomes
// rho' J^T r), and keeps (r, J); the cost function is not kept. marginalize()
// orders the tangent space [marginalized m | kept n], accumulates
//   H = sum J^T J,  b = sum J^T r
// and forms the Schur complement
//   H* = H_nn - H_nm H_mm^+ H_mn,   b* = b_n - H_nm H_mm^+ b_m,
// where H_mm^+ is the eigen-decomposition pseudo-inverse (eigenvalues at or
// below the threshold count as zero: a marginalized direction that no
// residual constrains carries no information). H* is then decomposed,
// H* = V diag(l) V^T, keeping the rank eigenvalues above the threshold, and
// the prior is
//   r(x) = r0 + J0 (x [-] x0),  J0 = diag(sqrt l) V^T,  r0 = diag(1/sqrt l) V^T b*
// so that 1/2 |r|^2 has gradient b* and Gauss-Newton Hessian H* at x0, i.e.
// the same quadratic model of the kept states as the full problem. [-] is
// x - x0 for Euclidean blocks and pose_minus for pose blocks. J0 is never
// relinearized (first-estimate Jacobians): only the chain rule of [-] at the
// current x enters its Jacobian, diag(I, Jr^-1(Log(q0^-1 q))) for poses.
//
// Thresholds: an eigenvalue l counts when l > max(min_eigenvalue,
// relative_eigenvalue * l_max). The information is in whitened units, so the
// default 1e-8 means a standard deviation above 1e4 times the factor's unit
// is treated as unconstrained.
#pragma once

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <memory>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace crvios::optimization {

struct MarginalizationOptions {
  double min_eigenvalue = 1e-8;
  double relative_eigenvalue = 1e-14;
};

/// The prior as a Ceres cost function on the kept blocks, in the order of
/// parameter_blocks(). Jacobians are lifted for pose blocks
/// (pose_manifold.hpp), plain for Euclidean ones; jacobians == nullptr or
/// jacobians[k] == nullptr means not wanted.
class MarginalizationPrior final : public ceres::CostFunction {
 public:
  struct Block {
    double* address;  ///< where the block lived when marginalized
    int size;         ///< ambient
    int tangent_size;
    bool pose;
    std::vector<double> x0;  ///< linearization point (ambient)
  };

  MarginalizationPrior(std::vector<Block> blocks, Eigen::MatrixXd J0, Eigen::VectorXd r0);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  /// The kept blocks at their addresses during marginalization; add the
  /// prior with the blocks' current addresses in this order.
  std::vector<double*> parameter_blocks() const;
  const std::vector<Block>& blocks() const { return blocks_; }
  int rank() const { return static_cast<int>(r0_.size()); }
  /// H* = J0^T J0 and b* = J0^T r0 over the kept tangent space.
  Eigen::MatrixXd information() const { return J0_.transpose() * J0_; }
  Eigen::VectorXd gradient() const { return J0_.transpose() * r0_; }

 private:
  std::vector<Block> blocks_;
  std::vector<int> offsets_;  ///< tangent offset of each block in J0
  Eigen::MatrixXd J0_;
  Eigen::VectorXd r0_;
};

class Marginalizer {
 public:
  explicit Marginalizer(MarginalizationOptions options = {});

  /// Declares a 7-double block as a pose (pose_manifold.hpp); undeclared
  /// blocks are Euclidean. Throws std::logic_error if the block was already
  /// used by add_residual as Euclidean.
  void set_pose_block(double* values);
  /// The block will be marginalized out (any time before marginalize()).
  void marginalize_block(double* values);

  /// Linearizes one residual block now, at the current values of `blocks`
  /// (sizes as cost.parameter_block_sizes()). loss == nullptr: squared loss.
  /// Returns false, and drops the residual, if cost.Evaluate fails (e.g. a
  /// point behind the camera). Throws std::invalid_argument on a block count
  /// or size mismatch.
  bool add_residual(const ceres::CostFunction& cost, const ceres::LossFunction* loss,
                    const std::vector<double*>& blocks);
  /// As add_residual for a residual on kept blocks only: a prior the
  /// problem carried until now (vins's prior on the time offset) whose
  /// information moves into the new prior. The caller stops adding it to
  /// the problem, so that it is not counted twice.
  bool add_kept_residual(const ceres::CostFunction& cost, const ceres::LossFunction* loss,
                         const std::vector<double*>& blocks);

  /// The prior on the kept blocks, or nullptr when nothing is kept or the
  /// Schur complement has rank 0. Throws std::logic_error if a residual
  /// touches no marginalized block (it belongs in the problem, not the
  /// prior: adding it would count its information twice) or no block is
  /// marginalized.
  std::unique_ptr<MarginalizationPrior> marginalize() const;

 private:
  struct BlockInfo {
    int size;
    bool pose;
    std::vector<double> x0;
  };
  struct Linearized {
    std::vector<double*> blocks;
    std::vector<Eigen::MatrixXd> J;  ///< tangent Jacobian per block
    Eigen::VectorXd r;
    bool kept_only = false;  ///< from add_kept_residual
  };
  BlockInfo& block(double* values, int size);
  bool marginalized(double* values) const { return marginalized_.count(values) != 0; }

  MarginalizationOptions options_;
  std::unordered_map<double*, BlockInfo> blocks_;
  std::vector<double*> block_order_;  ///< first-seen order, for a deterministic layout
  std::unordered_set<double*> pose_blocks_;
  std::unordered_set<double*> marginalized_;
  std::vector<Linearized> residuals_;
};

}  // namespace crvios::optimization
