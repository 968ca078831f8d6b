// Timed CLI: how the row order of the collocation KKT matrix decides the fill of its LDL^T factor.
//
// Builds the KKT pattern [[H, J^T], [J, -1e-8 I]] of eq. (29) on N nodes from the NLP's per-node
// structure (trajopt::node_structure), fills it with random quasi-definite values (H diagonally
// dominant, so any order factors without pivoting) and factors it with Eigen's SimplicialLDLT in
// three orders: approximate minimum degree (what MUMPS uses here), all variables then all
// constraints, and stage by stage (node k's 20 variables, then interval k's 16 defects). Then the
// project's own kernel (stagewise_ldl.cpp, through the MA27 entry points Ipopt calls) on the same
// matrix in Ipopt's layout (variables, then constraints) with the stage-order hint: the issue-11
// comparison of Eigen's SimplicialLDLT (natural order on the stage-permuted matrix, inertia from
// the signs of D) against ours, in one run; then Eigen in our kernel's place (the values copied in,
// our two rank rules applied from L and D afterwards), and ours again to show order effects. Prints
// nnz(L) and the mean numeric factorisation time.
// Usage: ecoflight_bench_kkt_order [N] [repeats]
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "ecoflight/trajopt/node_derivatives.hpp"
#include "ma27_sequence.hpp"
#include "stagewise_ldl.hpp"

namespace {

using SpMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;
constexpr int kVars = ecoflight::trajopt::kNodeVars;  // 20
constexpr int kDefects = ecoflight::sx::kSize;        // 16

/// The KKT matrix with rows placed by `var(k, i)` and `con(k, i)`.
template <class VarIndex, class ConIndex>
SpMat kkt(int N, VarIndex var, ConIndex con) {
  const auto st = ecoflight::trajopt::node_structure(ecoflight::DynamicsOptions{});
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Triplet<double>> t;
  for (int k = 0; k < N; ++k) {
    for (const auto& [r, c] : st.hess_pairs) {
      const double v = r == c ? 10.0 + u(rng) : 0.1 * u(rng);
      t.emplace_back(var(k, r), var(k, c), v);
      if (r != c) t.emplace_back(var(k, c), var(k, r), v);
    }
    for (int i = 0; i < kVars; ++i) t.emplace_back(var(k, i), var(k, i), 1.0);
  }
  for (int k = 0; k + 1 < N; ++k)
    for (int i = 0; i < kDefects; ++i) {
      for (int side = 0; side < 2; ++side)
        for (int c : st.jac_cols[static_cast<std::size_t>(i)]) {
          const double v = u(rng) + (c == i ? (side ? 1.0 : -1.0) : 0.0);
          t.emplace_back(con(k, i), var(k + side, c), v);
          t.emplace_back(var(k + side, c), con(k, i), v);
        }
      t.emplace_back(con(k, i), con(k, i), -1e-8);
    }
  const int n = N * kVars + (N - 1) * kDefects;
  SpMat m(n, n);
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

template <class Ordering>
void report(const char* name, const SpMat& a, int repeats) {
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Ordering> ldlt;
  ldlt.analyzePattern(a);
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < repeats; ++r) ldlt.factorize(a);
  const auto t1 = std::chrono::steady_clock::now();
  const long nnz_l = static_cast<long>(ldlt.matrixL().nestedExpression().nonZeros());
  const long negative = static_cast<long>((ldlt.vectorD().array() < 0.0).count());
  std::printf("%-28s nnz(L) %9ld  factorisation %8.2f ms  negative pivots %ld  %s\n", name, nnz_l,
              std::chrono::duration<double, std::milli>(t1 - t0).count() / repeats, negative,
              ldlt.info() == Eigen::Success ? "ok" : "FAILED");
}

/// Eigen's SimplicialLDLT standing in for our kernel, timed for what the MA27 shim would have to
/// do with it: scatter the values into the (stage-permuted) matrix, factor with the natural order,
/// then apply our two rank rules (stagewise_ldl.cpp: |d_k| against the largest entry of row k and
/// against the terms d_k is the difference of, |a_kk| + sum_i l_ki^2 |d_i|) from L and D after the
/// fact, and count the negative pivots. Eigen cannot stop at the first bad pivot, so it always
/// factors the whole matrix.
void report_eigen_in_our_place(const char* name, const SpMat& a, int repeats) {
  SpMat m = a;
  m.makeCompressed();
  const std::vector<double> values(m.valuePtr(), m.valuePtr() + m.nonZeros());
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::NaturalOrdering<int>> ldlt;
  ldlt.analyzePattern(m);
  const int n = static_cast<int>(m.rows());
  std::vector<double> rowmax(static_cast<std::size_t>(n)), size(static_cast<std::size_t>(n));
  int rank = n, negative = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < repeats; ++r) {
    std::copy(values.begin(), values.end(), m.valuePtr());  // the scatter of Ipopt's values
    ldlt.factorize(m);
    std::fill(rowmax.begin(), rowmax.end(), 0.0);
    std::fill(size.begin(), size.end(), 0.0);
    for (int j = 0; j < n; ++j)
      for (SpMat::InnerIterator it(m, j); it; ++it)
        if (it.row() >= j) {
          const auto i = static_cast<std::size_t>(it.row());
          rowmax[i] = std::max(rowmax[i], std::abs(it.value()));
          if (it.row() == j) size[i] += std::abs(it.value());
        }
    const auto& L = ldlt.matrixL().nestedExpression();
    const auto& D = ldlt.vectorD();
    for (int j = 0; j < n; ++j)
      for (SpMat::InnerIterator it(L, j); it; ++it)
        if (it.row() > j) size[static_cast<std::size_t>(it.row())] += it.value() * it.value() * std::abs(D[j]);
    rank = n, negative = 0;
    for (int k = 0; k < n; ++k) {
      const double dk = D[k];
      if (!std::isfinite(dk) || std::abs(dk) <= ecoflight::trajopt::kkt::kTinyPivot * std::max(1.0, rowmax[static_cast<std::size_t>(k)]) ||
          std::abs(dk) <= ecoflight::trajopt::kkt::kCancellation * size[static_cast<std::size_t>(k)]) {
        rank = k;
        break;
      }
      negative += dk < 0.0;
    }
  }
  const auto t1 = std::chrono::steady_clock::now();
  std::printf("%-28s nnz(L) %9ld  factorisation %8.2f ms  negative pivots %d  %s (rank %d of %d)\n", name,
              static_cast<long>(ldlt.matrixL().nestedExpression().nonZeros()), std::chrono::duration<double, std::milli>(t1 - t0).count() / repeats,
              negative, rank == n ? "ok" : "RANK DEFICIENT", rank, n);
}

/// The project's kernel through Ipopt's MA27 sequence (analysis, then `repeats` factorisations of
/// the same values), rows ordered by `hint`.
void report_stagewise(const char* name, const SpMat& a, const ecoflight::trajopt::kkt::OrderingHint& hint, int repeats) {
  namespace kkt = ecoflight::trajopt::kkt;
  std::vector<int> irn, icn;
  std::vector<double> val;
  for (int j = 0; j < a.outerSize(); ++j)
    for (SpMat::InnerIterator it(a, j); it; ++it)
      if (it.row() >= j) irn.push_back(static_cast<int>(it.row()) + 1), icn.push_back(j + 1), val.push_back(it.value());
  kkt::ScopedHint scope(&hint);
  kkt::Ma27Sequence ma27(static_cast<int>(a.rows()), irn, icn);
  if (const int flag = ma27.analyse(); flag != 0) {
    std::printf("%-28s analysis FAILED (flag %d)\n", name, flag);
    return;
  }
  int flag = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < repeats; ++r) flag = ma27.factor(val);
  const auto t1 = std::chrono::steady_clock::now();
  const auto st = kkt::last_stats();
  std::printf("%-28s nnz(L) %9ld  factorisation %8.2f ms  negative pivots %d  %s%s\n", name, st.nnz_l,
              std::chrono::duration<double, std::milli>(t1 - t0).count() / repeats, ma27.negative_pivots(), flag == 0 ? "ok" : "FAILED",
              st.hinted ? "" : " (not hinted: minimum degree)");
}

}  // namespace

int main(int argc, char** argv) {
  const int N = argc > 1 ? std::atoi(argv[1]) : 500;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  if (N < 3 || repeats < 1) {
    std::fprintf(stderr, "usage: %s [N >= 3] [repeats >= 1]\n", argv[0]);
    return 2;
  }
  const int nv = N * kVars;
  const SpMat split = kkt(N, [](int k, int i) { return k * kVars + i; }, [nv](int k, int i) { return nv + k * kDefects + i; });
  const SpMat staged = kkt(N, [](int k, int i) { return k * (kVars + kDefects) + i; },
                           [](int k, int i) { return k * (kVars + kDefects) + kVars + i; });
  std::printf("KKT of N = %d nodes: order %ld, %ld non-zeros\n", N, static_cast<long>(split.rows()),
              static_cast<long>(split.nonZeros()));
  report<Eigen::AMDOrdering<int>>("minimum degree (AMD)", split, repeats);
  report<Eigen::NaturalOrdering<int>>("variables, then constraints", split, repeats);
  report<Eigen::NaturalOrdering<int>>("stage by stage", staged, repeats);
  // Ipopt's layout is the split one; the hint puts node k's variables, then interval k's defects.
  ecoflight::trajopt::kkt::OrderingHint hint;
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < kVars; ++i) hint.var_key.push_back(k * (kVars + kDefects) + i);
  hint.var_fixed.assign(hint.var_key.size(), 0);
  hint.var_diagonal.assign(hint.var_key.size(), 1);
  for (int k = 0; k + 1 < N; ++k)
    for (int i = 0; i < kDefects; ++i) hint.con_key.push_back(k * (kVars + kDefects) + kVars + i);
  hint.con_equality.assign(hint.con_key.size(), 1);
  report_stagewise("ours (stagewise_ldl, hinted)", split, hint, repeats);
  report_eigen_in_our_place("Eigen + our rank rules", staged, repeats);
  report_stagewise("ours again (order effects)", split, hint, repeats);
  return 0;
}
