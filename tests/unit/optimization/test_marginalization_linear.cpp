// The marginalization prior on linear-Gaussian problems, where the
// marginal is known in closed form.
#include <crvios/optimization/marginalization.hpp>

#include <doctest/doctest.h>

#include <Eigen/LU>
#include <Eigen/QR>
#include <random>

using namespace crvios::optimization;

namespace {

/// r = sum_k A_k x_k - b over Euclidean blocks.
class LinearCost final : public ceres::CostFunction {
 public:
  LinearCost(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd b) : A_(std::move(A)), b_(std::move(b)) {
    set_num_residuals(static_cast<int>(b_.size()));
    for (const auto& Ak : A_) mutable_parameter_block_sizes()->push_back(static_cast<int>(Ak.cols()));
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::VectorXd r = -b_;
    for (std::size_t k = 0; k < A_.size(); ++k) {
      r += A_[k] * Eigen::Map<const Eigen::VectorXd>(x[k], A_[k].cols());
      if (jacobians != nullptr && jacobians[k] != nullptr) {
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[k], A_[k].rows(),
                                                                                         A_[k].cols()) = A_[k];
      }
    }
    Eigen::Map<Eigen::VectorXd>(residuals, r.size()) = r;
    return true;
  }
  const std::vector<Eigen::MatrixXd>& A() const { return A_; }
  const Eigen::VectorXd& b() const { return b_; }

 private:
  std::vector<Eigen::MatrixXd> A_;
  Eigen::VectorXd b_;
};

struct Term {
  std::unique_ptr<LinearCost> cost;
  std::vector<int> blocks;
};

/// min over the marginalized coordinates of 1/2 sum |r|^2, the kept ones
/// fixed at x_kept (least squares, minimum-norm when rank deficient).
double marginal_cost(const std::vector<Term>& terms, const std::vector<int>& sizes, const std::vector<bool>& marg,
                     const std::vector<Eigen::VectorXd>& x_kept) {
  int rows = 0, m = 0;
  std::vector<int> offset(sizes.size(), -1);
  for (std::size_t k = 0; k < sizes.size(); ++k) {
    if (marg[k]) {
      offset[k] = m;
      m += sizes[k];
    }
  }
  for (const Term& t : terms) rows += static_cast<int>(t.cost->b().size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows, m);
  Eigen::VectorXd c(rows);  // residual with the marginalized part at zero
  int row = 0;
  for (const Term& t : terms) {
    const int n = static_cast<int>(t.cost->b().size());
    Eigen::VectorXd r = -t.cost->b();
    for (std::size_t j = 0; j < t.blocks.size(); ++j) {
      const int blk = t.blocks[j];
      if (marg[blk]) {
        A.block(row, offset[blk], n, sizes[blk]) = t.cost->A()[j];
      } else {
        r += t.cost->A()[j] * x_kept[blk];
      }
    }
    c.segment(row, n) = r;
    row += n;
  }
  const Eigen::VectorXd xm = A.completeOrthogonalDecomposition().solve(-c);
  return 0.5 * (A * xm + c).squaredNorm();
}

double prior_cost(const MarginalizationPrior& prior, const std::vector<double*>& blocks) {
  Eigen::VectorXd r(prior.rank());
  REQUIRE(prior.Evaluate(blocks.data(), r.data(), nullptr));
  return 0.5 * r.squaredNorm();
}

}  // namespace

TEST_CASE("marginalizing a linear-Gaussian problem gives the Schur complement and the exact marginal") {
  std::mt19937 rng(1);
  std::normal_distribution<double> n01;
  const auto random = [&](int r, int c) {
    Eigen::MatrixXd M(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) M(i, j) = n01(rng);
    return M;
  };
  const std::vector<int> sizes{3, 2, 4};  // x0 marginalized; x1, x2 kept
  std::vector<Eigen::VectorXd> x{random(3, 1), random(2, 1), random(4, 1)};
  std::vector<Term> terms;
  terms.push_back({std::make_unique<LinearCost>(std::vector<Eigen::MatrixXd>{random(4, 3), random(4, 2)}, random(4, 1)),
                   {0, 1}});
  terms.push_back({std::make_unique<LinearCost>(std::vector<Eigen::MatrixXd>{random(5, 3), random(5, 4)}, random(5, 1)),
                   {0, 2}});
  terms.push_back({std::make_unique<LinearCost>(std::vector<Eigen::MatrixXd>{random(2, 3)}, random(2, 1)), {0}});

  Marginalizer marginalizer;
  marginalizer.marginalize_block(x[0].data());
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(11, 9);
  Eigen::VectorXd r(11);
  const std::vector<int> column{0, 3, 5};
  int row = 0;
  for (const Term& t : terms) {
    std::vector<double*> blocks;
    for (int b : t.blocks) blocks.push_back(x[b].data());
    REQUIRE(marginalizer.add_residual(*t.cost, nullptr, blocks));
    const int n = static_cast<int>(t.cost->b().size());
    Eigen::VectorXd rk = -t.cost->b();
    for (std::size_t j = 0; j < t.blocks.size(); ++j) {
      J.block(row, column[t.blocks[j]], n, sizes[t.blocks[j]]) = t.cost->A()[j];
      rk += t.cost->A()[j] * x[t.blocks[j]];
    }
    r.segment(row, n) = rk;
    row += n;
  }
  const auto prior = marginalizer.marginalize();
  REQUIRE(prior);
  REQUIRE(prior->parameter_blocks() == std::vector<double*>{x[1].data(), x[2].data()});
  CHECK(prior->rank() == 6);

  // The Schur complement by hand.
  const Eigen::MatrixXd H = J.transpose() * J;
  const Eigen::VectorXd g = J.transpose() * r;
  const Eigen::MatrixXd H_schur = H.bottomRightCorner(6, 6) -
                                  H.bottomLeftCorner(6, 3) * H.topLeftCorner(3, 3).inverse() * H.topRightCorner(3, 6);
  const Eigen::VectorXd g_schur = g.tail(6) - H.bottomLeftCorner(6, 3) * H.topLeftCorner(3, 3).inverse() * g.head(3);
  CHECK((prior->information() - H_schur).cwiseAbs().maxCoeff() < 1e-10 * H_schur.cwiseAbs().maxCoeff());
  CHECK((prior->gradient() - g_schur).cwiseAbs().maxCoeff() < 1e-10 * g_schur.cwiseAbs().maxCoeff());

  // The prior's cost is the exact marginal up to a constant, anywhere.
  const std::vector<bool> marg{true, false, false};
  const double marginal_at_x0 = marginal_cost(terms, sizes, marg, x);
  const double prior_at_x0 = prior_cost(*prior, {x[1].data(), x[2].data()});
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<Eigen::VectorXd> moved = x;
    moved[1] += random(2, 1);
    moved[2] += random(4, 1);
    const double expected = marginal_cost(terms, sizes, marg, moved) - marginal_at_x0;
    const double actual = prior_cost(*prior, {moved[1].data(), moved[2].data()}) - prior_at_x0;
    CHECK(actual == doctest::Approx(expected).epsilon(1e-9));
  }
}

TEST_CASE("marginalization handles rank deficiency in the marginalized and the kept blocks") {
  // xm (2) is seen only through xm0 + xm1; x1 (3) only through its first two
  // coordinates: H_mm has rank 1 and the prior rank 2.
  Eigen::VectorXd xm(2), x1(3);
  xm << 0.3, -0.2;
  x1 << 1.0, 2.0, -1.0;
  Eigen::MatrixXd A_m(2, 2), A_1(2, 3);
  A_m << 1, 1, 2, 2;
  A_1 << 1, 0, 0, 0.5, 1, 0;
  Eigen::VectorXd b(2);
  b << 0.1, -0.4;
  std::vector<Term> terms;
  terms.push_back({std::make_unique<LinearCost>(std::vector<Eigen::MatrixXd>{A_m, A_1}, b), {0, 1}});
  Eigen::MatrixXd A_p(1, 2);
  A_p << 1, 1;
  Eigen::VectorXd b_p(1);
  b_p << 0.05;
  terms.push_back({std::make_unique<LinearCost>(std::vector<Eigen::MatrixXd>{A_p}, b_p), {0}});

  Marginalizer marginalizer;
  marginalizer.marginalize_block(xm.data());
  REQUIRE(marginalizer.add_residual(*terms[0].cost, nullptr, {xm.data(), x1.data()}));
  REQUIRE(marginalizer.add_residual(*terms[1].cost, nullptr, {xm.data()}));
  const auto prior = marginalizer.marginalize();
  REQUIRE(prior);
  // Three residuals in one combination of xm and two of x1: eliminating xm
  // leaves two independent constraints on x1, none on its third coordinate.
  CHECK(prior->rank() == 2);
  CHECK(prior->information().allFinite());

  const std::vector<int> sizes{2, 3};
  const std::vector<bool> marg{true, false};
  const std::vector<Eigen::VectorXd> x{xm, x1};
  const double marginal_at_x0 = marginal_cost(terms, sizes, marg, x);
  const double prior_at_x0 = prior_cost(*prior, {x1.data()});
  for (const Eigen::Vector3d& d : {Eigen::Vector3d(0.5, 0, 0), Eigen::Vector3d(-0.2, 0.7, 3.0)}) {
    Eigen::VectorXd moved = x1 + d;
    const double expected = marginal_cost(terms, sizes, marg, {xm, moved}) - marginal_at_x0;
    const double actual = prior_cost(*prior, {moved.data()}) - prior_at_x0;
    CHECK(actual == doctest::Approx(expected).epsilon(1e-9));
  }
}

TEST_CASE("marginalizer refuses misuse") {
  Eigen::VectorXd a(2), c(2);
  a << 1, 2;
  c << 3, 4;
  const LinearCost cost({Eigen::MatrixXd::Identity(2, 2)}, Eigen::VectorXd::Zero(2));
  Marginalizer none_marked;
  REQUIRE(none_marked.add_residual(cost, nullptr, {a.data()}));
  CHECK_THROWS_AS(none_marked.marginalize(), std::logic_error);

  Marginalizer stray;
  stray.marginalize_block(a.data());
  REQUIRE(stray.add_residual(cost, nullptr, {a.data()}));
  REQUIRE(stray.add_residual(cost, nullptr, {c.data()}));  // touches no marginalized block
  CHECK_THROWS_AS(stray.marginalize(), std::logic_error);

  Marginalizer sizes;
  CHECK_THROWS_AS(sizes.add_residual(cost, nullptr, {a.data(), c.data()}), std::invalid_argument);
  Marginalizer only_marginalized;
  only_marginalized.marginalize_block(a.data());
  REQUIRE(only_marginalized.add_residual(cost, nullptr, {a.data()}));
  CHECK(only_marginalized.marginalize() == nullptr);  // nothing kept
}
