// Internal: a sparse LDL^T factorisation of Ipopt's KKT matrix in the elimination order of the
// collocation stages, served to Ipopt through the MA27 calling convention.
//
// Why: MUMPS with AMD fills the factor of the N = 500 KKT matrix with 1.5 M entries and spends
// 90 % of the solve in it. Ordered stage by stage (node k's variables, then the defect
// multipliers of interval k, then node k + 1, ...) the same matrix factors with about 0.3 M
// entries: the order a Riccati recursion eliminates an optimal-control KKT system in.
//
// Pivots are 1x1 in a static order, so the order must give every row a nonzero pivot. It is
// chosen greedily from the hint's keys: the row of smallest key whose pivot is structurally
// nonzero goes next; a row qualifies by its own diagonal (a bound or a Hessian diagonal) or through
// a partner, a neighbour eliminated before it (each eliminated row partners one waiting row, else
// two rows fed by one elimination cancel to an exact zero pivot). Thus a defect row follows a
// variable it constrains, and a position (empty Hessian row, no bound) follows the defect that
// integrates it.
//
// How it plugs in: Ipopt 3.11 (Debian) has no public linear-solver plug-in header, but its HSL
// loader takes MA27's four entry points from the caller (LSL_setMA27). We implement those four
// functions. All state lives in the arrays Ipopt allocates for MA27 (IKEEP, IW, A), so the
// solver has no global state, frees nothing itself and is reentrant; the only per-thread input
// is the ordering hint below. Inertia comes from the signs of D (Sylvester's law); a pivot that
// is tiny against its row, or against the terms it is the difference of, is reported as MA27's
// "rank deficient" (IFLAG = 3), on which Ipopt regularises the matrix and factors again, exactly
// as it does with MA27. There are no 2x2 pivots: a system that needs them is only factored after
// that regularisation.
//
// Without a hint (or when the matrix is not the hinted one, e.g. in Ipopt's restoration phase)
// the rows are ordered by approximate minimum degree; the factorisation is then still exact
// whenever it succeeds, with more fill and more zero pivots (regularised by Ipopt).
//
// ECOFLIGHT_KKT_DEBUG=1 in the environment prints one line per factorisation to stderr (order,
// inertia, rank, pivot range, largest |L|).
#pragma once

#include <vector>

namespace ecoflight::trajopt::kkt {

/// Elimination order of the rows of Ipopt's KKT matrix, given on the TNLP's variables and
/// constraints: rows are eliminated in increasing key. Ipopt's internal layout is
/// [free variables, slacks of inequalities, equality multipliers, inequality multipliers];
/// a slack takes its constraint's key minus 0.25.
struct OrderingHint {
  std::vector<double> var_key;     // per TNLP variable
  std::vector<char> var_fixed;     // 1 where x_l == x_u (Ipopt removes the variable)
  std::vector<char> var_diagonal;  // 1 where the KKT diagonal is structurally nonzero (a bound or a Hessian diagonal)
  std::vector<double> con_key;     // per TNLP constraint
  std::vector<char> con_equality;  // 1 where g_l == g_u
};

/// Makes `hint` the ordering hint of the calling thread while in scope (nullptr: none).
class ScopedHint {
 public:
  explicit ScopedHint(const OrderingHint* hint);
  ~ScopedHint();
  ScopedHint(const ScopedHint&) = delete;
  ScopedHint& operator=(const ScopedHint&) = delete;

 private:
  const OrderingHint* previous_;
};

/// Hands the four entry points below to Ipopt as MA27 (idempotent, thread safe). Afterwards
/// Ipopt's option linear_solver=ma27 selects this solver.
void install_as_ma27();

/// What the last analysis/factorisation on the calling thread did (tests and benchmarks).
/// The two rank-deficiency rules of the factorisation (Ipopt then regularises and factors again):
inline constexpr double kTinyPivot = 1e-13;    // |d_k| below this times the largest |entry| of row k
inline constexpr double kCancellation = 1e-14;  // |d_k| below this times the terms it was computed from

struct Stats {
  int n = 0;                // matrix order
  long nnz_l = 0;           // entries of L below the diagonal
  bool hinted = false;      // ordered by the hint (else minimum degree)
  int negative_pivots = 0;  // inertia: number of negative eigenvalues
  int rank = 0;             // pivots accepted before a tiny one (n when regular)
  long factorizations = 0;  // numeric factorisations on this thread so far
};
Stats last_stats();

// MA27's entry points (Fortran calling convention: everything by pointer, 1-based indices).
// Only the arguments Ipopt uses are meaningful; see the .cpp for the array layouts.
void ma27id(int* icntl, double* cntl);
void ma27ad(int* n, int* nz, const int* irn, const int* icn, int* iw, int* liw, int* ikeep, int* iw1, int* nsteps,
            int* iflag, int* icntl, double* cntl, int* info, double* ops);
void ma27bd(int* n, int* nz, const int* irn, const int* icn, double* a, int* la, int* iw, int* liw, int* ikeep,
            int* nsteps, int* maxfrt, int* iw1, int* icntl, double* cntl, int* info);
void ma27cd(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt, double* rhs, int* iw1, int* nsteps,
            int* icntl, double* info);

}  // namespace ecoflight::trajopt::kkt
