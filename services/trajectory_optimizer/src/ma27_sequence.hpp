// Internal (tests and benchmarks): Ipopt's calling sequence of the MA27 entry points of
// stagewise_ldl.hpp, as its Ma27TSolverInterface makes it: ma27id, ma27ad, allocation of exactly
// what the analysis recommends, ma27bd (again for each new set of values), ma27cd.
#pragma once

#include <algorithm>
#include <vector>

#include "stagewise_ldl.hpp"

namespace ecoflight::trajopt::kkt {

class Ma27Sequence {
 public:
  /// The pattern: n rows, entries (irn[e], icn[e]), 1-based, one triangle (MA27's input). The
  /// vectors must outlive this object.
  Ma27Sequence(int n, const std::vector<int>& irn, const std::vector<int>& icn)
      : n_(n), nz_(static_cast<int>(irn.size())), irn_(irn), icn_(icn) {
    ma27id(icntl_, cntl_);
  }
  /// ma27ad; then A and IW sized as it recommends. Returns MA27's flag (info[0]; 0: ok).
  int analyse() {
    ikeep_.assign(static_cast<std::size_t>(3 * n_), 0);
    iw1_.assign(static_cast<std::size_t>(2 * n_), 0);
    std::vector<int> iw_tmp(16);
    int liw_tmp = 16, iflag = 0;
    double ops = 0.0;
    ma27ad(&n_, &nz_, irn_.data(), icn_.data(), iw_tmp.data(), &liw_tmp, ikeep_.data(), iw1_.data(), &nsteps_, &iflag, icntl_, cntl_,
           info_, &ops);
    if (info_[0] != 0) return info_[0];
    la_ = info_[4], liw_ = info_[5];
    a_.assign(static_cast<std::size_t>(la_), 0.0);
    iw_.assign(static_cast<std::size_t>(liw_), 0);
    return 0;
  }
  /// ma27bd on `values` (one per pattern entry). Returns MA27's flag (0: ok, 3: rank deficient, ...).
  int factor(const std::vector<double>& values) {
    std::copy(values.begin(), values.end(), a_.begin());
    ma27bd(&n_, &nz_, irn_.data(), icn_.data(), a_.data(), &la_, iw_.data(), &liw_, ikeep_.data(), &nsteps_, &maxfrt_, iw1_.data(),
           icntl_, cntl_, info_);
    return info_[0];
  }
  /// ma27cd: overwrites `rhs` (n values) with the solution of the last factorisation.
  void solve(double* rhs) {
    std::vector<double> w(static_cast<std::size_t>(std::max(maxfrt_, 1)));
    std::vector<int> iw1s(static_cast<std::size_t>(std::max(nsteps_, 1)));
    ma27cd(&n_, a_.data(), &la_, iw_.data(), &liw_, w.data(), &maxfrt_, rhs, iw1s.data(), &nsteps_, icntl_, cntl_);
  }
  /// The factorisation's negative pivots (MA27's INFO(15): the inertia Ipopt reads).
  int negative_pivots() const { return info_[14]; }

 private:
  int n_, nz_;
  const std::vector<int>& irn_;
  const std::vector<int>& icn_;
  int icntl_[30];
  double cntl_[5];
  int info_[20] = {};
  int nsteps_ = 0, la_ = 0, liw_ = 0, maxfrt_ = 0;
  std::vector<int> ikeep_, iw1_, iw_;
  std::vector<double> a_;
};

}  // namespace ecoflight::trajopt::kkt
