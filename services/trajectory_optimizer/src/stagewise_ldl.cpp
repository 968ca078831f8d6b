#include "stagewise_ldl.hpp"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <HSLLoader.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <numeric>
#include <queue>

namespace ecoflight::trajopt::kkt {

// Array layouts (all indices 0-based inside our own arrays).
//
// IKEEP (3n ints, written by ma27ad, read by ma27bd):
//   [0] magic  [1] key  [2] n  [3] nnz_a  [4] nnz_l  [5] hinted   [6 .. 6+n) perm (new -> old)
//   (n >= 3 is needed for the 6 + n <= 3n entries; smaller matrices are ordered naturally and
//   carry no header.)
// IW (ints, written by ma27bd, read by ma27cd):
//   header[8]: magic, key, n, nz, nnz_a, nnz_l, hinted, unused
//   perm[n] parent[n] lp[n+1] ap[n+1] ai[nnz_a] map[nz] li[nnz_l] flag[n] pattern[n] lnz[n]
//   rp[n+1] rows[nnz_l]: the pattern of each row of L in the order the numeric phase visits it
// A (doubles): values[nz] (Ipopt's input, kept) ax[nnz_a] lx[nnz_l] d[n] y[n]
//   ax is the permuted matrix, upper triangle by columns (column j holds rows i <= j, the
//   diagonal last); map sends input entry e to its slot in ax (duplicates add up).
// W (maxfrt = n doubles, given to ma27cd): the permuted right-hand side.

namespace {

constexpr int kMagic = 0x4b4b5431;  // "KKT1"
constexpr int kIkeepHeader = 6;
constexpr int kIwHeader = 8;

thread_local const OrderingHint* t_hint = nullptr;
thread_local Stats t_stats;

int next_key() {
  static std::atomic<int> counter{0x1234};
  return counter.fetch_add(0x9e37, std::memory_order_relaxed) & 0x7fffffff;
}

/// Keys and "diagonal structurally nonzero" flags of Ipopt's internal rows from the hint, or
/// empty when the hint does not describe a matrix of order n (no hint, or another system such as
/// the restoration phase's).
std::vector<double> hinted_keys(int n, std::vector<char>& diag) {
  diag.clear();
  if (!t_hint) return {};
  const OrderingHint& h = *t_hint;
  std::vector<double> keys;
  keys.reserve(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < h.var_key.size(); ++i)
    if (!h.var_fixed[i]) keys.push_back(h.var_key[i]), diag.push_back(h.var_diagonal[i]);
  for (std::size_t j = 0; j < h.con_key.size(); ++j)
    if (!h.con_equality[j]) keys.push_back(h.con_key[j] - 0.25), diag.push_back(1);  // slack: barrier term
  for (std::size_t j = 0; j < h.con_key.size(); ++j)
    if (h.con_equality[j]) keys.push_back(h.con_key[j]), diag.push_back(0);
  for (std::size_t j = 0; j < h.con_key.size(); ++j)
    if (!h.con_equality[j]) keys.push_back(h.con_key[j]), diag.push_back(0);
  if (static_cast<int>(keys.size()) != n) return {};
  return keys;
}

/// Elimination order from keys: repeatedly the row of smallest key whose pivot is structurally
/// nonzero. A row qualifies by its own diagonal (a bound or a Hessian diagonal) or through a
/// partner: a neighbour eliminated before it, which adds -a_ij^2 / d_j to its diagonal. Each
/// eliminated row partners at most one row (the one of smallest key still waiting): two rows fed by
/// the same single elimination would see a rank-one Schur complement, and the second pivot would
/// cancel to exactly zero. So a defect row follows a variable it constrains, and a variable with an
/// empty diagonal (a position) follows the defect that integrates it. Rows left without a partner
/// are appended in key order; a zero pivot there is reported as rank deficiency.
std::vector<int> eligible_order(int n, int nz, const int* irn, const int* icn, const std::vector<double>& keys,
                                std::vector<char> eligible) {
  std::vector<int> deg(static_cast<std::size_t>(n) + 1, 0);
  for (int e = 0; e < nz; ++e) {
    const int r = irn[e] - 1, c = icn[e] - 1;
    if (r == c) continue;
    ++deg[static_cast<std::size_t>(r) + 1], ++deg[static_cast<std::size_t>(c) + 1];
  }
  for (int i = 0; i < n; ++i) deg[static_cast<std::size_t>(i) + 1] += deg[static_cast<std::size_t>(i)];
  std::vector<int> adj(static_cast<std::size_t>(deg[static_cast<std::size_t>(n)]));
  std::vector<int> pos(deg.begin(), deg.end() - 1);
  for (int e = 0; e < nz; ++e) {
    const int r = irn[e] - 1, c = icn[e] - 1;
    if (r == c) continue;
    adj[static_cast<std::size_t>(pos[static_cast<std::size_t>(r)]++)] = c;
    adj[static_cast<std::size_t>(pos[static_cast<std::size_t>(c)]++)] = r;
  }
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  for (int i = 0; i < n; ++i)
    if (eligible[static_cast<std::size_t>(i)]) heap.emplace(keys[static_cast<std::size_t>(i)], i);
  std::vector<char> done(static_cast<std::size_t>(n), 0);
  std::vector<int> perm;
  perm.reserve(static_cast<std::size_t>(n));
  while (!heap.empty()) {
    const int i = heap.top().second;
    heap.pop();
    if (done[static_cast<std::size_t>(i)]) continue;
    done[static_cast<std::size_t>(i)] = 1;
    perm.push_back(i);
    int partner = -1;
    for (int p = deg[static_cast<std::size_t>(i)]; p < deg[static_cast<std::size_t>(i) + 1]; ++p) {
      const int j = adj[static_cast<std::size_t>(p)];
      if (!eligible[static_cast<std::size_t>(j)] &&
          (partner < 0 || keys[static_cast<std::size_t>(j)] < keys[static_cast<std::size_t>(partner)]))
        partner = j;
    }
    if (partner >= 0) {
      eligible[static_cast<std::size_t>(partner)] = 1;
      heap.emplace(keys[static_cast<std::size_t>(partner)], partner);
    }
  }
  if (static_cast<int>(perm.size()) < n) {
    std::vector<int> rest;
    for (int i = 0; i < n; ++i)
      if (!done[static_cast<std::size_t>(i)]) rest.push_back(i);
    std::stable_sort(rest.begin(), rest.end(),
                     [&](int a, int b) { return keys[static_cast<std::size_t>(a)] < keys[static_cast<std::size_t>(b)]; });
    perm.insert(perm.end(), rest.begin(), rest.end());
  }
  return perm;
}

/// Approximate minimum degree on the symmetric pattern (Eigen's AMD).
std::vector<int> amd_order(int n, int nz, const int* irn, const int* icn) {
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<std::size_t>(2 * nz + n));
  for (int e = 0; e < nz; ++e) {
    const int r = irn[e] - 1, c = icn[e] - 1;
    if (r < 0 || c < 0 || r >= n || c >= n) continue;
    t.emplace_back(r, c, 1.0);
    t.emplace_back(c, r, 1.0);
  }
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, 1.0);
  Eigen::SparseMatrix<double, Eigen::ColMajor, int> m(n, n);
  m.setFromTriplets(t.begin(), t.end());
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> p;
  Eigen::AMDOrdering<int> amd;
  amd(m.selfadjointView<Eigen::Lower>(), p);  // p maps old -> new
  std::vector<int> perm(static_cast<std::size_t>(n));
  for (int old = 0; old < n; ++old) perm[static_cast<std::size_t>(p.indices()[old])] = old;
  return perm;
}

struct Sizes {
  int nnz_a = 0;
  long nnz_l = 0;
};

/// Symbolic analysis for the ordering `perm` (new -> old): the elimination tree and the column
/// counts of L; with `fill`, also the permuted upper pattern (ap, ai, map) and L's column
/// pointers (lp). Work arrays are the caller's.
Sizes symbolic(int n, int nz, const int* irn, const int* icn, const int* perm, int* iperm, int* ap, int* ai, int* map,
               int* parent, int* lp, int* flag, int* lnz, bool fill) {
  for (int k = 0; k < n; ++k) iperm[perm[k]] = k;
  // Column counts of the permuted upper triangle (each column also gets its diagonal).
  std::vector<std::int64_t> entry(static_cast<std::size_t>(nz) + static_cast<std::size_t>(n));
  for (int e = 0; e < nz; ++e) {
    const int i = iperm[irn[e] - 1], j = iperm[icn[e] - 1];
    const int col = std::max(i, j), row = std::min(i, j);
    entry[static_cast<std::size_t>(e)] = (static_cast<std::int64_t>(col) << 32) | static_cast<std::int64_t>(row);
  }
  for (int k = 0; k < n; ++k)
    entry[static_cast<std::size_t>(nz + k)] = (static_cast<std::int64_t>(k) << 32) | static_cast<std::int64_t>(k);
  std::vector<std::int64_t> uniq(entry);
  std::sort(uniq.begin(), uniq.end());
  uniq.erase(std::unique(uniq.begin(), uniq.end()), uniq.end());
  Sizes s;
  s.nnz_a = static_cast<int>(uniq.size());
  std::vector<int> cp(static_cast<std::size_t>(n) + 1, 0);  // column pointers of the permuted upper pattern
  for (auto v : uniq) ++cp[static_cast<std::size_t>((v >> 32) + 1)];
  for (int k = 0; k < n; ++k) cp[static_cast<std::size_t>(k + 1)] += cp[static_cast<std::size_t>(k)];
  if (fill) {
    std::copy(cp.begin(), cp.end(), ap);
    for (std::size_t q = 0; q < uniq.size(); ++q) ai[q] = static_cast<int>(uniq[q] & 0xffffffff);
    for (int e = 0; e < nz; ++e)
      map[e] = static_cast<int>(std::lower_bound(uniq.begin(), uniq.end(), entry[static_cast<std::size_t>(e)]) - uniq.begin());
  }
  // Elimination tree and the number of entries in each column of L (row-subtree walk).
  for (int k = 0; k < n; ++k) {
    parent[k] = -1;
    flag[k] = k;
    lnz[k] = 0;
    for (int p = cp[static_cast<std::size_t>(k)]; p < cp[static_cast<std::size_t>(k + 1)]; ++p) {
      int i = static_cast<int>(uniq[static_cast<std::size_t>(p)] & 0xffffffff);
      while (i < k && flag[i] != k) {
        if (parent[i] == -1) parent[i] = k;
        ++lnz[i];
        flag[i] = k;
        i = parent[i];
      }
    }
  }
  long total = 0;
  for (int k = 0; k < n; ++k) {
    if (fill) lp[k] = static_cast<int>(total);
    total += lnz[k];
  }
  if (fill) lp[n] = static_cast<int>(total);
  s.nnz_l = total;
  return s;
}

std::vector<int> choose_order(int n, int nz, const int* irn, const int* icn, bool& hinted) {
  std::vector<char> diag;
  const std::vector<double> keys = hinted_keys(n, diag);
  hinted = !keys.empty();
  if (!hinted) return amd_order(n, nz, irn, icn);
  return eligible_order(n, nz, irn, icn, keys, diag);
}

struct IwView {
  int* hdr;
  int *perm, *parent, *lp, *ap, *ai, *map, *li, *flag, *pattern, *lnz, *rp, *rows;
};
IwView iw_view(int* iw, int n, int nz, int nnz_a, long nnz_l) {
  IwView v{};
  v.hdr = iw;
  int* p = iw + kIwHeader;
  v.perm = p, p += n;
  v.parent = p, p += n;
  v.lp = p, p += n + 1;
  v.ap = p, p += n + 1;
  v.ai = p, p += nnz_a;
  v.map = p, p += nz;
  v.li = p, p += nnz_l;
  v.flag = p, p += n;
  v.pattern = p, p += n;
  v.lnz = p, p += n;
  v.rp = p, p += n + 1;
  v.rows = p;
  return v;
}
long iw_size(int n, int nz, int nnz_a, long nnz_l) { return kIwHeader + 8L * n + 3 + nnz_a + nz + 2 * nnz_l; }

/// The structure of L (value independent): for row k, the columns i < k with l_ki != 0 in the
/// topological order of the elimination tree, as the up-looking factorisation visits them; and
/// the row indices of each column (li), in the order that factorisation appends them.
void row_patterns(int n, const IwView& v) {
  long q = 0;
  for (int k = 0; k < n; ++k) v.lnz[k] = 0;
  for (int k = 0; k < n; ++k) {
    v.rp[k] = static_cast<int>(q);
    int top = n;
    v.flag[k] = k;
    for (int p = v.ap[k]; p < v.ap[k + 1]; ++p) {
      int i = v.ai[p];
      int len = 0;
      for (; v.flag[i] != k; i = v.parent[i]) {
        v.pattern[len++] = i;
        v.flag[i] = k;
      }
      while (len > 0) v.pattern[--top] = v.pattern[--len];
    }
    for (; top < n; ++top) {
      const int i = v.pattern[top];
      v.rows[q++] = i;
      v.li[v.lp[i] + v.lnz[i]++] = k;
    }
  }
  v.rp[n] = static_cast<int>(q);
}
long a_size(int n, int nz, int nnz_a, long nnz_l) { return static_cast<long>(nz) + nnz_a + nnz_l + 2L * n; }

}  // namespace

ScopedHint::ScopedHint(const OrderingHint* hint) : previous_(t_hint) { t_hint = hint; }
ScopedHint::~ScopedHint() { t_hint = previous_; }

Stats last_stats() { return t_stats; }

void install_as_ma27() {
  static std::once_flag once;
  std::call_once(once, [] {
    LSL_setMA27(&ma27ad, &ma27bd, &ma27cd, &ma27id);
  });
}

void ma27id(int* icntl, double* cntl) {
  for (int i = 0; i < 30; ++i) icntl[i] = 0;
  for (int i = 0; i < 5; ++i) cntl[i] = 0.0;
  cntl[0] = 1e-8;  // Ipopt overwrites it with ma27_pivtol
}

void ma27ad(int* n_, int* nz_, const int* irn, const int* icn, int*, int*, int* ikeep, int*, int* nsteps, int* iflag,
            int*, double*, int* info, double* ops) {
  const int n = *n_, nz = *nz_;
  for (int i = 0; i < 20; ++i) info[i] = 0;
  *iflag = 0;
  for (int e = 0; e < nz; ++e)
    if (irn[e] < 1 || irn[e] > n || icn[e] < 1 || icn[e] > n) {
      info[0] = *iflag = 1;  // Ipopt treats any nonzero flag of the analysis as fatal
      info[1] = e + 1;
      return;
    }
  bool hinted = false;
  std::vector<int> perm = n >= 3 ? choose_order(n, nz, irn, icn, hinted) : std::vector<int>{};
  if (n < 3) {
    perm.resize(static_cast<std::size_t>(n));
    std::iota(perm.begin(), perm.end(), 0);
  }
  std::vector<int> iperm(static_cast<std::size_t>(n)), parent(static_cast<std::size_t>(n)),
      flag(static_cast<std::size_t>(n)), lnz(static_cast<std::size_t>(n));
  const Sizes s = symbolic(n, nz, irn, icn, perm.data(), iperm.data(), nullptr, nullptr, nullptr, parent.data(), nullptr,
                           flag.data(), lnz.data(), false);
  if (n >= 3) {
    ikeep[0] = kMagic, ikeep[1] = next_key(), ikeep[2] = n, ikeep[3] = s.nnz_a;
    ikeep[4] = static_cast<int>(s.nnz_l), ikeep[5] = hinted ? 1 : 0;
    std::copy(perm.begin(), perm.end(), ikeep + kIkeepHeader);
  }
  *nsteps = 1;
  info[4] = static_cast<int>(a_size(n, nz, s.nnz_a, s.nnz_l));   // NRLNEC: doubles needed in A
  info[5] = static_cast<int>(iw_size(n, nz, s.nnz_a, s.nnz_l));  // NIRNEC: ints needed in IW
  double flops = 0.0;
  for (int k = 0; k < n; ++k) flops += static_cast<double>(lnz[static_cast<std::size_t>(k)]) * lnz[static_cast<std::size_t>(k)];
  *ops = flops;
  t_stats.n = n;
  t_stats.nnz_l = s.nnz_l;
  t_stats.hinted = hinted;
}

void ma27bd(int* n_, int* nz_, const int* irn, const int* icn, double* a, int* la, int* iw, int* liw, int* ikeep,
            int*, int* maxfrt, int*, int*, double* cntl, int* info) {
  const int n = *n_, nz = *nz_;
  for (int i = 0; i < 20; ++i) info[i] = 0;
  // The analysis from ma27ad (or, for n < 3, the natural order).
  std::vector<int> natural;
  const int* perm = nullptr;
  int key = 0, nnz_a = 0;
  long nnz_l = 0;
  bool hinted = false;
  if (n >= 3 && ikeep[0] == kMagic && ikeep[2] == n) {
    key = ikeep[1], nnz_a = ikeep[3], nnz_l = ikeep[4], hinted = ikeep[5] != 0;
    perm = ikeep + kIkeepHeader;
  } else {
    natural.resize(static_cast<std::size_t>(n));
    std::iota(natural.begin(), natural.end(), 0);
    perm = natural.data();
    std::vector<int> ip(static_cast<std::size_t>(n)), par(static_cast<std::size_t>(n)), fl(static_cast<std::size_t>(n)),
        ln(static_cast<std::size_t>(n));
    const Sizes s = symbolic(n, nz, irn, icn, perm, ip.data(), nullptr, nullptr, nullptr, par.data(), nullptr, fl.data(),
                             ln.data(), false);
    nnz_a = s.nnz_a, nnz_l = s.nnz_l, key = -1;
  }
  const long need_iw = iw_size(n, nz, nnz_a, nnz_l), need_a = a_size(n, nz, nnz_a, nnz_l);
  if (*liw < need_iw) {
    info[0] = -3, info[1] = static_cast<int>(need_iw);
    return;
  }
  if (*la < need_a) {
    info[0] = -4, info[1] = static_cast<int>(need_a);
    return;
  }
  IwView v = iw_view(iw, n, nz, nnz_a, nnz_l);
  const bool cached = key != -1 && v.hdr[0] == kMagic && v.hdr[1] == key && v.hdr[2] == n && v.hdr[3] == nz &&
                      v.hdr[4] == nnz_a && v.hdr[5] == static_cast<int>(nnz_l);
  if (!cached) {
    std::copy(perm, perm + n, v.perm);
    std::vector<int> iperm(static_cast<std::size_t>(n));
    symbolic(n, nz, irn, icn, v.perm, iperm.data(), v.ap, v.ai, v.map, v.parent, v.lp, v.flag, v.lnz, true);
    row_patterns(n, v);
    v.hdr[0] = kMagic, v.hdr[1] = key, v.hdr[2] = n, v.hdr[3] = nz, v.hdr[4] = nnz_a;
    v.hdr[5] = static_cast<int>(nnz_l), v.hdr[6] = hinted ? 1 : 0;
  }
  const double* vals = a;
  double* ax = a + nz;
  double* lx = ax + nnz_a;
  double* d = lx + nnz_l;
  double* y = d + n;
  std::fill(ax, ax + nnz_a, 0.0);
  for (int e = 0; e < nz; ++e) ax[v.map[e]] += vals[e];

  // Up-looking LDL^T: row k of L from a sparse triangular solve along the elimination tree; lnz
  // counts the entries of each column computed so far.
  const double tiny = std::max(kTinyPivot, cntl[0] * 1e-5);
  // A pivot that is the difference of terms a billion times larger is cancellation, not data.
  const double cancel = std::max(kCancellation, cntl[0] * 1e-6);
  int negatives = 0, rank = n;
  bool bad = false;
  for (int k = 0; k < n; ++k) y[k] = 0.0;
  for (int k = 0; k < n && !bad; ++k) {
    v.lnz[k] = 0;
    double rowmax = 0.0;
    for (int p = v.ap[k]; p < v.ap[k + 1]; ++p) {
      y[v.ai[p]] += ax[p];
      rowmax = std::max(rowmax, std::abs(ax[p]));
    }
    double dk = y[k];
    double size = std::abs(dk);  // |a_kk| + sum |l_ki^2 d_i|: what d_k is the difference of
    y[k] = 0.0;
    for (int t = v.rp[k]; t < v.rp[k + 1]; ++t) {
      const int i = v.rows[t];
      const double yi = y[i];
      y[i] = 0.0;
      const int p2 = v.lp[i] + v.lnz[i];
      for (int p = v.lp[i]; p < p2; ++p) y[v.li[p]] -= lx[p] * yi;
      const double l = yi / d[i];
      dk -= l * yi;
      size += std::abs(l * yi);
      lx[p2] = l;  // li[p2] == k: the structure is fixed (row_patterns)
      ++v.lnz[i];
    }
    if (!std::isfinite(dk)) {
      bad = true;
      rank = k;
      break;
    }
    if (std::abs(dk) <= tiny * std::max(1.0, rowmax) || std::abs(dk) <= cancel * size) {
      if (std::getenv("ECOFLIGHT_KKT_DEBUG")) std::fprintf(stderr, "kkt tiny pivot %.3g at position %d (row %d)\n", dk, k, v.perm[k]);
      rank = k;
      break;
    }
    d[k] = dk;
    if (dk < 0.0) ++negatives;
  }
  *maxfrt = std::max(n, 1);
  info[14] = negatives;
  ++t_stats.factorizations;
  t_stats.negative_pivots = negatives;
  t_stats.rank = rank;
  if (std::getenv("ECOFLIGHT_KKT_DEBUG")) {
    double dmin = 1e300, dmax = 0;
    for (int k = 0; k < rank; ++k) dmin = std::min(dmin, std::abs(d[k])), dmax = std::max(dmax, std::abs(d[k]));
    double lmax = 0;
    for (long p = 0; p < nnz_l && rank == n; ++p) lmax = std::max(lmax, std::abs(lx[p]));
    std::fprintf(stderr, "kkt nnz_l=%ld n=%d hinted=%d neg=%d rank=%d |d| in [%.3g, %.3g] max|L|=%.3g\n", nnz_l, n, hinted ? 1 : 0, negatives, rank, dmin, dmax, lmax);
  }
  if (bad) {
    info[0] = -5;  // not factorisable (non-finite pivot)
    info[1] = rank + 1;
  } else if (rank < n) {
    info[0] = 3;  // rank deficient: Ipopt regularises and factors again
    info[1] = rank;
  }
}

void ma27cd(int* n_, double* a, int*, int* iw, int*, double* w, int*, double* rhs, int*, int*, int*, double*) {
  const int n = *n_;
  const int nz = iw[3], nnz_a = iw[4];
  const long nnz_l = iw[5];
  IwView v = iw_view(iw, n, nz, nnz_a, nnz_l);
  const double* lx = a + nz + nnz_a;
  const double* d = lx + nnz_l;
  double* x = w;
  for (int k = 0; k < n; ++k) x[k] = rhs[v.perm[k]];
  for (int j = 0; j < n; ++j) {  // L x = b (L stored by columns)
    const double xj = x[j];
    for (int p = v.lp[j]; p < v.lp[j + 1]; ++p) x[v.li[p]] -= lx[p] * xj;
  }
  for (int j = 0; j < n; ++j) x[j] /= d[j];
  for (int j = n - 1; j >= 0; --j) {  // L^T x = y
    double s = x[j];
    for (int p = v.lp[j]; p < v.lp[j + 1]; ++p) s -= lx[p] * x[v.li[p]];
    x[j] = s;
  }
  for (int k = 0; k < n; ++k) rhs[v.perm[k]] = x[k];
}

}  // namespace ecoflight::trajopt::kkt
