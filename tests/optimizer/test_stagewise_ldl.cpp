// The stage-ordered LDL^T behind Ipopt's MA27 slot: driven here through the same call sequence
// Ipopt's Ma27TSolverInterface uses (ma27id, ma27ad, allocate, ma27bd, ma27cd), and compared with
// dense Eigen solutions and eigenvalue counts; then end to end inside Ipopt against MUMPS.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <random>
#include <vector>

#include "ecoflight/config.hpp"
#include "ecoflight/trajopt/trajectory_optimizer.hpp"
#include "ma27_sequence.hpp"
#include "stagewise_ldl.hpp"

namespace kkt = ecoflight::trajopt::kkt;

namespace {

struct Triplets {
  int n = 0;
  std::vector<int> irn, icn;  // 1-based
  std::vector<double> val;
  void add(int i, int j, double v) { irn.push_back(i + 1), icn.push_back(j + 1), val.push_back(v); }
  Eigen::MatrixXd dense() const {
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
    for (std::size_t e = 0; e < val.size(); ++e) {
      const int i = irn[e] - 1, j = icn[e] - 1;
      a(i, j) += val[e];
      if (i != j) a(j, i) += val[e];
    }
    return a;
  }
};

struct Result {
  int analyse_flag = 0, factor_flag = 0, negatives = -1;
  Eigen::VectorXd x;
};

/// Ipopt's sequence: analysis, allocation of exactly what it recommends, factorisation, solve.
Result run(const Triplets& t, const Eigen::VectorXd& b) {
  kkt::Ma27Sequence ma27(t.n, t.irn, t.icn);
  Result r;
  r.analyse_flag = ma27.analyse();
  if (r.analyse_flag != 0) return r;
  r.factor_flag = ma27.factor(t.val);
  r.negatives = ma27.negative_pivots();
  if (r.factor_flag != 0) return r;
  std::vector<double> rhs(b.data(), b.data() + t.n);
  ma27.solve(rhs.data());
  r.x = Eigen::Map<Eigen::VectorXd>(rhs.data(), t.n);
  return r;
}

int negative_eigenvalues(const Eigen::MatrixXd& a) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(a);
  return static_cast<int>((es.eigenvalues().array() < 0.0).count());
}

/// A KKT matrix [[H, J^T], [J, -dc I]] of a chain: `stages` blocks of nv variables with an
/// indefinite H and nc constraints coupling stage k to stage k + 1 (like collocation defects).
/// Variables `empty` of each interior stage have an empty H row (like positions; at the two ends
/// they are the fixed boundary states, which Ipopt removes: here they get a diagonal instead).
Triplets chain_kkt(int stages, int nv, int nc, unsigned seed, double dc, std::vector<int> empty = {}) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Triplets t;
  const int n_var = stages * nv, n_con = (stages - 1) * nc;
  t.n = n_var + n_con;
  for (int k = 0; k < stages; ++k) {
    auto is_empty = [&](int i) {
      return k > 0 && k + 1 < stages && std::find(empty.begin(), empty.end(), i) != empty.end();
    };
    for (int i = 0; i < nv; ++i) {
      if (is_empty(i)) continue;
      t.add(k * nv + i, k * nv + i, 2.0 * u(rng) + 0.5);  // diagonal may be negative
      for (int j = 0; j < i; ++j)
        if (!is_empty(j) && u(rng) > 0.3) t.add(k * nv + i, k * nv + j, 0.3 * u(rng));
    }
  }
  for (int k = 0; k + 1 < stages; ++k)
    for (int c = 0; c < nc; ++c) {
      const int row = n_var + k * nc + c;
      t.add(row, k * nv + c, -1.0 + 0.1 * u(rng));        // the state it integrates, at k
      t.add(row, (k + 1) * nv + c, 1.0 + 0.1 * u(rng));   // and at k + 1
      t.add(row, (k + 1) * nv + (c + 1) % nv, 0.2 * u(rng));
      if (dc != 0.0) t.add(row, row, -dc);
    }
  return t;
}

kkt::OrderingHint chain_hint(int stages, int nv, int nc, const std::vector<int>& empty = {}) {
  kkt::OrderingHint h;
  for (int k = 0; k < stages; ++k)
    for (int i = 0; i < nv; ++i) {
      h.var_key.push_back(64.0 * k + i);
      h.var_fixed.push_back(0);
      const bool interior = k > 0 && k + 1 < stages;
      h.var_diagonal.push_back(interior && std::find(empty.begin(), empty.end(), i) != empty.end() ? 0 : 1);
    }
  for (int k = 0; k + 1 < stages; ++k)
    for (int c = 0; c < nc; ++c) h.con_key.push_back(64.0 * k + nv + 1 + c), h.con_equality.push_back(1);
  return h;
}

}  // namespace

TEST(StagewiseLdl, SolvesAnIndefiniteKktSystemWithTheRightInertiaWithoutAHint) {
  // Minimum degree may pivot on a constraint row first, so give those rows Ipopt's regularisation
  // (-delta_c on the diagonal); with delta_c = 0 this order can meet a zero pivot (next test).
  const Triplets t = chain_kkt(12, 6, 4, 1, 1e-4);
  const Eigen::MatrixXd a = t.dense();
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(t.n, -1.0, 2.0);
  const Result r = run(t, b);
  ASSERT_EQ(r.analyse_flag, 0);
  ASSERT_EQ(r.factor_flag, 0);
  EXPECT_FALSE(kkt::last_stats().hinted);
  EXPECT_EQ(r.negatives, negative_eigenvalues(a));
  EXPECT_LT((a * r.x - b).norm() / b.norm(), 1e-10);
}

TEST(StagewiseLdl, WithoutRegularisationMinimumDegreeMayMeetAZeroPivotAndSaysSo) {
  const Triplets t = chain_kkt(12, 6, 4, 1, 0.0);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(t.n);
  const Result r = run(t, b);
  // Either it factors (then exactly), or it reports the rank deficiency; never a wrong solve.
  if (r.factor_flag == 0) {
    const Eigen::MatrixXd a = t.dense();
    EXPECT_EQ(r.negatives, negative_eigenvalues(a));
    EXPECT_LT((a * r.x - b).norm() / b.norm(), 1e-8);
  } else {
    EXPECT_EQ(r.factor_flag, 3);
  }
}

TEST(StagewiseLdl, HintedStageOrderGivesTheSameSolutionAndInertia) {
  // Variable 0 of every stage has an empty Hessian row and no bound, like a position: its pivot
  // exists only after the constraint that integrates it has been eliminated.
  const std::vector<int> empty{0};
  const Triplets t = chain_kkt(40, 8, 6, 2, 0.0, empty);
  const kkt::OrderingHint hint = chain_hint(40, 8, 6, empty);
  const kkt::ScopedHint scoped(&hint);
  const Eigen::MatrixXd a = t.dense();
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(t.n);
  const Result r = run(t, b);
  ASSERT_EQ(r.factor_flag, 0);
  EXPECT_TRUE(kkt::last_stats().hinted);
  EXPECT_EQ(r.negatives, negative_eigenvalues(a));
  EXPECT_EQ(kkt::last_stats().negative_pivots, r.negatives);
  EXPECT_LT((a * r.x - b).norm() / b.norm(), 1e-9);
}

TEST(StagewiseLdl, EitherExactOrRankDeficientNeverSilentlyWrong) {
  // With 1x1 pivots only, some orders meet a (near) zero pivot: then the solver must say "rank
  // deficient" (IFLAG 3; Ipopt regularises and factors again), never return a wrong solve.
  int factored = 0;
  for (unsigned seed = 1; seed <= 20; ++seed)
    for (const std::vector<int>& empty : {std::vector<int>{0}, std::vector<int>{0, 1}}) {
      const Triplets t = chain_kkt(30, 8, 6, seed, 0.0, empty);
      const kkt::OrderingHint hint = chain_hint(30, 8, 6, empty);
      const kkt::ScopedHint scoped(&hint);
      const Eigen::VectorXd b = Eigen::VectorXd::Ones(t.n);
      const Result r = run(t, b);
      if (r.factor_flag == 3) continue;
      ASSERT_EQ(r.factor_flag, 0) << "seed " << seed;
      ++factored;
      const Eigen::MatrixXd a = t.dense();
      EXPECT_EQ(r.negatives, negative_eigenvalues(a)) << "seed " << seed;
      EXPECT_LT((a * r.x - b).norm() / b.norm(), 1e-8) << "seed " << seed;
    }
  EXPECT_GT(factored, 20);  // and the usual case is that it factors
}

TEST(StagewiseLdl, HintForAnotherMatrixFallsBackToMinimumDegree) {
  const Triplets t = chain_kkt(10, 5, 3, 3, 1e-6);
  const kkt::OrderingHint hint = chain_hint(11, 5, 3);  // one stage too many: not this matrix
  const kkt::ScopedHint scoped(&hint);
  const Result r = run(t, Eigen::VectorXd::Ones(t.n));
  ASSERT_EQ(r.factor_flag, 0);
  EXPECT_FALSE(kkt::last_stats().hinted);
  EXPECT_EQ(r.negatives, negative_eigenvalues(t.dense()));
}

TEST(StagewiseLdl, DuplicatesAddUpAndEitherTriangleIsAccepted) {
  Triplets lower = chain_kkt(6, 4, 2, 4, 0.0);
  Triplets mixed;
  mixed.n = lower.n;
  for (std::size_t e = 0; e < lower.val.size(); ++e) {
    const int i = lower.irn[e] - 1, j = lower.icn[e] - 1;
    if (e % 2 == 0) {  // transposed, and split in two halves
      mixed.add(j, i, 0.5 * lower.val[e]);
      mixed.add(j, i, 0.5 * lower.val[e]);
    } else {
      mixed.add(i, j, lower.val[e]);
    }
  }
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(lower.n, 1.0, 3.0);
  const Result a = run(lower, b), c = run(mixed, b);
  ASSERT_EQ(a.factor_flag, 0);
  ASSERT_EQ(c.factor_flag, 0);
  EXPECT_LT((a.x - c.x).norm(), 1e-10 * a.x.norm());
}

TEST(StagewiseLdl, ASingularMatrixIsReportedRankDeficient) {
  Triplets t = chain_kkt(5, 4, 2, 5, 0.0);
  // A variable coupled to nothing and with a zero diagonal: the matrix is singular.
  t.n += 1;
  t.add(t.n - 1, t.n - 1, 0.0);
  const Result r = run(t, Eigen::VectorXd::Ones(t.n));
  EXPECT_EQ(r.factor_flag, 3);  // MA27's "rank deficient": Ipopt regularises and factors again
  EXPECT_LT(kkt::last_stats().rank, t.n);
}

TEST(StagewiseLdl, ReportsTheSpaceItNeedsWhenGivenTooLittle) {
  const Triplets t = chain_kkt(6, 4, 2, 6, 0.0);
  int icntl[30], n = t.n, nz = static_cast<int>(t.val.size()), nsteps = 0, iflag = 0, info[20], liw_tmp = 1, maxfrt = 0;
  double cntl[5], ops = 0.0;
  kkt::ma27id(icntl, cntl);
  std::vector<int> ikeep(static_cast<std::size_t>(3 * n)), iw1(static_cast<std::size_t>(2 * n)), tmp(1);
  kkt::ma27ad(&n, &nz, t.irn.data(), t.icn.data(), tmp.data(), &liw_tmp, ikeep.data(), iw1.data(), &nsteps, &iflag, icntl,
              cntl, info, &ops);
  const int need_a = info[4], need_iw = info[5];
  int la = need_a, liw = need_iw - 1;
  std::vector<double> a(static_cast<std::size_t>(la));
  std::vector<int> iw(static_cast<std::size_t>(need_iw));
  std::copy(t.val.begin(), t.val.end(), a.begin());
  kkt::ma27bd(&n, &nz, t.irn.data(), t.icn.data(), a.data(), &la, iw.data(), &liw, ikeep.data(), &nsteps, &maxfrt,
              iw1.data(), icntl, cntl, info);
  EXPECT_EQ(info[0], -3);
  EXPECT_EQ(info[1], need_iw);
  liw = need_iw, la = need_a - 1;
  kkt::ma27bd(&n, &nz, t.irn.data(), t.icn.data(), a.data(), &la, iw.data(), &liw, ikeep.data(), &nsteps, &maxfrt,
              iw1.data(), icntl, cntl, info);
  EXPECT_EQ(info[0], -4);
  EXPECT_EQ(info[1], need_a);
}

TEST(StagewiseLdl, OutOfRangeIndicesFailTheAnalysis) {
  Triplets t = chain_kkt(4, 3, 2, 7, 0.0);
  t.irn[0] = t.n + 1;
  const Result r = run(t, Eigen::VectorXd::Ones(t.n));
  EXPECT_NE(r.analyse_flag, 0);
}

TEST(StagewiseLdl, IpoptWithItMatchesMumpsOnACoarseLanding) {
  using namespace ecoflight;
  using namespace ecoflight::trajopt;
  const Config cfg = default_config();
  const Vehicle v = Vehicle::from(cfg.params);
  Problem p = paper_landing(22.0, true);
  p.nodes = 80;
  OptimizerConfig a = cfg.optimizer, b = cfg.optimizer;
  a.ipopt.linear_solver = "stagewise";
  b.ipopt.linear_solver = "mumps";
  const Solution sa = TrajectoryOptimizer(v, a).solve(p);
  EXPECT_TRUE(kkt::last_stats().hinted);
  EXPECT_GT(kkt::last_stats().factorizations, 0);
  const Solution sb = TrajectoryOptimizer(v, b).solve(p);
  ASSERT_TRUE(sa.success) << sa.status_text;
  ASSERT_TRUE(sb.success) << sb.status_text;
  // Same problem, same tolerance: the two local optima agree to 0.5 % (the landing is non-convex,
  // and the two factorisations round differently, so bit equality is not expected).
  EXPECT_NEAR(sa.energy_J, sb.energy_J, 5e-3 * sb.energy_J);
  EXPECT_LT(sa.max_defect, 1e-5);
}
