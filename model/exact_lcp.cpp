#include "model/exact_lcp.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <ode/ode.h>
#include <cholmod.h>

static_assert(sizeof(dReal) == sizeof(double), "the exact solver's LCP needs ODE in double precision");

// ---------------------------------------------------------------------------------------------
// libode's internal entry points, as libode.so.8.0.2 (ODE 0.16.2) exports them. The LCP's argument
// layout in that version: A is n x n with row stride dPAD(n), only its lower triangle filled by
// dWorldStep; `pairsbx` interleaves (b, x) per row, `pairslh` (lo, hi); `w` (may be null) receives
// A x - b; rows with findex >= 0 are friction rows whose bounds scale with x[findex].
// ---------------------------------------------------------------------------------------------
class dxWorldProcessMemArena;
struct dxWorldProcessMemoryManager;
struct dxWorldProcessMemoryReserveInfo;
dxWorldProcessMemArena* dxAllocateTemporaryWorldProcessMemArena(std::size_t memreq, const dxWorldProcessMemoryManager*,
                                                                const dxWorldProcessMemoryReserveInfo*);
void dxFreeTemporaryWorldProcessMemArena(dxWorldProcessMemArena*);
std::size_t dxEstimateSolveLCPMemoryReq(unsigned n, bool outer_w_avail);

using OdeSolveLcp = void (*)(dxWorldProcessMemArena*, unsigned, dReal*, dReal*, dReal*, unsigned, dReal*, int*);
namespace {
constexpr const char* kSolveLcpSymbol = "_Z10dxSolveLCPP22dxWorldProcessMemArenajPdS1_S1_jS1_Pi";
constexpr const char* kOdeLibrary = "libode.so.8.0.2";
}  // namespace

// The interposer: libode's dWorldStep calls this (see the header).
void dxSolveLCP(dxWorldProcessMemArena* arena, unsigned n, dReal* A, dReal* pairsbx, dReal* w, unsigned nub,
                dReal* pairslh, int* findex);

namespace nw::model {
namespace {

using Clock = std::chrono::steady_clock;

// The interposer's mode and counters, per thread.
thread_local bool t_exact = false;
thread_local LcpCounters t_counters;
thread_local LcpFactorization t_factorization = LcpFactorization::Ldl;
thread_local LcpSink t_record;

struct Availability {
  bool ok = false;
  std::string why;
  OdeSolveLcp original = nullptr;
};

const Availability& availability() {
  static const Availability a = [] {
    Availability r;
    r.original = reinterpret_cast<OdeSolveLcp>(dlsym(RTLD_NEXT, kSolveLcpSymbol));
    if (!r.original) {
      r.why = "libode does not export dxSolveLCP with ODE 0.16's signature";
      return r;
    }
    Dl_info info{};
    char real[PATH_MAX];
    if (!dladdr(reinterpret_cast<void*>(r.original), &info) || !info.dli_fname ||
        !realpath(info.dli_fname, real)) {
      r.why = "cannot locate the library that defines dxSolveLCP";
      return r;
    }
    const char* base = std::strrchr(real, '/');
    base = base ? base + 1 : real;
    if (std::strcmp(base, kOdeLibrary) != 0) {
      r.why = std::string("dxSolveLCP comes from ") + base + ", not " + kOdeLibrary + " (ODE 0.16.2)";
      return r;
    }
    const char* cfg = dGetConfiguration();
    if (!cfg || !std::strstr(cfg, "ODE_double_precision")) {
      r.why = "libode is not built in double precision";
      return r;
    }
    void* resolved = dlsym(RTLD_DEFAULT, kSolveLcpSymbol);
    if (resolved != reinterpret_cast<void*>(&::dxSolveLCP)) {
      r.why = "the executable does not export its dxSolveLCP (libode would not call it)";
      return r;
    }
    r.ok = true;
    return r;
  }();
  return a;
}

OdeSolveLcp original_solver() {
  const OdeSolveLcp f = availability().original;
  if (!f) throw std::runtime_error("exact LCP: " + availability().why);
  return f;
}

void warn_unavailable_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    std::fprintf(stderr, "warning: solver 'exact' runs ODE's own LCP solver: %s\n", availability().why.c_str());
  });
}

// ---------------------------------------------------------------------------------------------
// Factorizations of the bilateral block A_BB. The pattern is its upper triangle in compressed
// columns (column r holds rows c <= r, ascending); values arrive in that order.
// ---------------------------------------------------------------------------------------------
class BilateralSolver {
 public:
  virtual ~BilateralSolver() = default;
  virtual void analyze(int nb, const std::vector<int>& colptr, const std::vector<int>& rowind) = 0;
  virtual bool factorize(const double* values) = 0;  // false: not positive definite
  virtual void solve(double* rhs, int ncols) = 0;     // in place, column-major nb x ncols
};

class DenseSolver final : public BilateralSolver {
 public:
  void analyze(int nb, const std::vector<int>& colptr, const std::vector<int>& rowind) override {
    colptr_ = colptr;
    rowind_ = rowind;
    m_.setZero(nb, nb);
    llt_ = Eigen::LLT<Eigen::MatrixXd, Eigen::Upper>(nb);
  }
  bool factorize(const double* v) override {
    const int nb = static_cast<int>(m_.rows());
    for (int r = 0; r < nb; ++r)
      for (int k = colptr_[r]; k < colptr_[r + 1]; ++k) m_(rowind_[k], r) = v[k];
    llt_.compute(m_);
    return llt_.info() == Eigen::Success;
  }
  void solve(double* rhs, int ncols) override {
    Eigen::Map<Eigen::MatrixXd> R(rhs, m_.rows(), ncols);
    llt_.solveInPlace(R);
  }

 private:
  std::vector<int> colptr_, rowind_;
  Eigen::MatrixXd m_;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Upper> llt_;
};

class EigenSimplicialSolver final : public BilateralSolver {
 public:
  void analyze(int nb, const std::vector<int>& colptr, const std::vector<int>& rowind) override {
    m_.resize(nb, nb);
    m_.resizeNonZeros(static_cast<Eigen::Index>(rowind.size()));
    std::copy(colptr.begin(), colptr.end(), m_.outerIndexPtr());
    std::copy(rowind.begin(), rowind.end(), m_.innerIndexPtr());
    std::fill(m_.valuePtr(), m_.valuePtr() + rowind.size(), 0.0);
    ldlt_.analyzePattern(m_);
  }
  bool factorize(const double* v) override {
    std::copy(v, v + m_.nonZeros(), m_.valuePtr());
    ldlt_.factorize(m_);
    return ldlt_.info() == Eigen::Success && (ldlt_.vectorD().array() > 0).all();
  }
  void solve(double* rhs, int ncols) override {
    Eigen::Map<Eigen::MatrixXd> R(rhs, m_.rows(), ncols);
    tmp_ = ldlt_.solve(R);
    R = tmp_;
  }

 private:
  Eigen::SparseMatrix<double> m_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper, Eigen::AMDOrdering<int>> ldlt_;
  Eigen::MatrixXd tmp_;
};

// One CHOLMOD context per thread.
struct CholmodContext {
  cholmod_common c{};
  CholmodContext() {
    cholmod_start(&c);
    c.supernodal = CHOLMOD_SIMPLICIAL;
    c.final_ll = 0;  // keep LDL^T
    c.nmethods = 1;
    c.method[0].ordering = CHOLMOD_AMD;
    c.postorder = 1;
    c.print = 0;
    c.error_handler = nullptr;
  }
  ~CholmodContext() { cholmod_finish(&c); }
  CholmodContext(const CholmodContext&) = delete;
  CholmodContext& operator=(const CholmodContext&) = delete;
};

class CholmodSolver final : public BilateralSolver {
 public:
  explicit CholmodSolver(cholmod_common* c) : c_(c) {}
  ~CholmodSolver() override {
    if (x_) cholmod_free_dense(&x_, c_);
    if (y_) cholmod_free_dense(&y_, c_);
    if (e_) cholmod_free_dense(&e_, c_);
    if (l_) cholmod_free_factor(&l_, c_);
    if (a_) cholmod_free_sparse(&a_, c_);
  }
  void analyze(int nb, const std::vector<int>& colptr, const std::vector<int>& rowind) override {
    nb_ = nb;
    a_ = cholmod_allocate_sparse(nb, nb, rowind.size(), 1, 1, 1, CHOLMOD_REAL, c_);
    if (!a_) throw std::bad_alloc();
    std::copy(colptr.begin(), colptr.end(), static_cast<int*>(a_->p));
    std::copy(rowind.begin(), rowind.end(), static_cast<int*>(a_->i));
    std::fill_n(static_cast<double*>(a_->x), rowind.size(), 0.0);
    l_ = cholmod_analyze(a_, c_);
    if (!l_) throw std::runtime_error("cholmod_analyze failed");
  }
  bool factorize(const double* v) override {
    std::copy(v, v + a_->nzmax, static_cast<double*>(a_->x));
    if (!cholmod_factorize(a_, l_, c_) || c_->status != CHOLMOD_OK || l_->minor < l_->n || l_->is_ll) return false;
    const int* lp = static_cast<const int*>(l_->p);
    const double* lx = static_cast<const double*>(l_->x);
    for (int j = 0; j < nb_; ++j)
      if (!(lx[lp[j]] > 0)) return false;  // the LDL^T diagonal D sits first in each column
    return true;
  }
  void solve(double* rhs, int ncols) override {
    cholmod_dense b{};
    b.nrow = static_cast<std::size_t>(nb_);
    b.ncol = static_cast<std::size_t>(ncols);
    b.nzmax = b.nrow * b.ncol;
    b.d = b.nrow;
    b.x = rhs;
    b.xtype = CHOLMOD_REAL;
    b.dtype = CHOLMOD_DOUBLE;
    if (!cholmod_solve2(CHOLMOD_A, l_, &b, nullptr, &x_, nullptr, &y_, &e_, c_))
      throw std::runtime_error("cholmod_solve2 failed");
    std::copy_n(static_cast<const double*>(x_->x), b.nzmax, rhs);
  }

 private:
  cholmod_common* c_;
  int nb_ = 0;
  cholmod_sparse* a_ = nullptr;
  cholmod_factor* l_ = nullptr;
  cholmod_dense *x_ = nullptr, *y_ = nullptr, *e_ = nullptr;
};

// Our own sparse LDL^T of A_BB, up-looking (one row of L per step: a sparse triangular solve along
// the elimination tree), in a fill-reducing AMD order found once per pattern. The same row solve,
// applied to a bounded row j without storing it into L, gives that row of the partial elimination:
// L_jB = (L_BB D)^-1 A_Bj. Then, with y = L_BB^-1 b_B,
//   S = A_NN - L_NB D L_NB^T,  r = b_N - L_NB y,  x_B = L_BB^-T (D^-1 y - L_NB^T x_N).
class PartialLdl {
 public:
  // `colptr`/`rowind`: A_BB's upper triangle by columns in the local B order. Rows flagged in
  // `boundary` (coupled to a bounded row) are ordered last, so that the bounded rows' elimination
  // (L_NB) only reaches the trailing block of the factor.
  void analyze(int nb, const std::vector<int>& colptr, const std::vector<int>& rowind, const std::vector<char>& boundary) {
    nb_ = nb;
    // The full symmetric pattern for AMD.
    Eigen::SparseMatrix<double> sym(nb, nb);
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(2 * rowind.size());
    for (int r = 0; r < nb; ++r)
      for (int k = colptr[static_cast<std::size_t>(r)]; k < colptr[static_cast<std::size_t>(r) + 1]; ++k) {
        trip.emplace_back(rowind[static_cast<std::size_t>(k)], r, 1.0);
        trip.emplace_back(r, rowind[static_cast<std::size_t>(k)], 1.0);
      }
    sym.setFromTriplets(trip.begin(), trip.end());
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> amd;
    Eigen::AMDOrdering<int>()(sym, amd);
    // Take whichever reading of the permutation (it or its inverse) fills less.
    std::vector<int> a(static_cast<std::size_t>(nb)), b(static_cast<std::size_t>(nb));
    for (int k = 0; k < nb; ++k) {
      a[static_cast<std::size_t>(k)] = amd.indices()[k];
      b[static_cast<std::size_t>(amd.indices()[k])] = k;
    }
    auto boundary_last = [&](std::vector<int>& order) {
      std::stable_partition(order.begin(), order.end(), [&](int r) { return !boundary[static_cast<std::size_t>(r)]; });
    };
    boundary_last(a);
    boundary_last(b);
    const std::size_t fa = symbolic(a, colptr, rowind), fb = symbolic(b, colptr, rowind);
    if (fb < fa) symbolic(b, colptr, rowind);
    else symbolic(a, colptr, rowind);
    lx_.resize(li_.size());
    d_.resize(static_cast<std::size_t>(nb));
    y_.assign(static_cast<std::size_t>(nb), 0.0);
    flag_.assign(static_cast<std::size_t>(nb), -1);
    stack_.resize(static_cast<std::size_t>(nb));
    pattern_.resize(static_cast<std::size_t>(nb));
    // The row patterns of L (each row's columns in an order where a column comes after those it
    // depends on) and where each entry lands in its column.
    rowptr_.assign(1, 0);
    rowpat_.clear();
    wpos_.clear();
    std::vector<int> fill(lp_.begin(), lp_.end() - 1);
    for (int k = 0; k < nb; ++k) {
      const std::size_t uk = static_cast<std::size_t>(k);
      int top = nb;
      flag_[uk] = k;
      for (int e = ap_[uk]; e < ap_[uk + 1]; ++e) top = reach(ai_[static_cast<std::size_t>(e)], k, top);
      for (int t = top; t < nb; ++t) {
        const int i = pattern_[static_cast<std::size_t>(t)];
        const int w = fill[static_cast<std::size_t>(i)]++;
        li_[static_cast<std::size_t>(w)] = k;
        rowpat_.push_back(i);
        wpos_.push_back(w);
      }
      rowptr_.push_back(static_cast<int>(rowpat_.size()));
    }
  }
  std::size_t nnz_l() const { return li_.size(); }

  // Numeric factorization from A_BB's values in the analyzed local order; false if not positive definite.
  // Numeric factorization from A_BB's values in the analyzed local order; false if not positive
  // definite. Follows the row patterns recorded at analysis: no tree walks here.
  [[gnu::noinline]] bool factorize(const double* values) {
    double* y = y_.data();
    double* lx = lx_.data();
    double* d = d_.data();
    const int* li = li_.data();
    for (int k = 0; k < nb_; ++k) {
      const std::size_t uk = static_cast<std::size_t>(k);
      for (int e = ap_[uk]; e < ap_[uk + 1]; ++e) y[ai_[static_cast<std::size_t>(e)]] += values[src_[static_cast<std::size_t>(e)]];
      double dk = y[k];
      y[k] = 0;
      for (int t = rowptr_[uk]; t < rowptr_[uk + 1]; ++t) {
        const int i = rowpat_[static_cast<std::size_t>(t)], w = wpos_[static_cast<std::size_t>(t)];
        const double yi = y[i];
        y[i] = 0;
        for (int p = lp_[static_cast<std::size_t>(i)]; p < w; ++p) y[li[p]] -= lx[p] * yi;
        const double lki = yi / d[i];
        dk -= lki * yi;
        lx[w] = lki;
      }
      if (!(dk > 0) || !std::isfinite(dk)) {
        std::fill(y_.begin(), y_.end(), 0.0);
        return false;
      }
      d[k] = dk;
    }
    return true;
  }

  // One bounded row: `a` holds A_Bj in the local B order (dense, length nb). Appends the nonzeros of
  // L_jB (positions in the factor's order) to idx/val.
  [[gnu::noinline]] void bounded_row(const double* a, std::vector<int>& idx, std::vector<double>& val) {
    if (mark_ == INT_MAX) {
      std::fill(flag_.begin(), flag_.end(), -1);
      mark_ = nb_;
    }
    const int mark = ++mark_;
    int top = nb_;
    for (int r = 0; r < nb_; ++r) {
      if (a[r] == 0) continue;
      const int i = pinv_[static_cast<std::size_t>(r)];
      y_[static_cast<std::size_t>(i)] += a[r];
      top = reach(i, mark, top);
    }
    for (int t = top; t < nb_; ++t) {
      const std::size_t i = static_cast<std::size_t>(pattern_[static_cast<std::size_t>(t)]);
      const double yi = y_[i];
      y_[i] = 0;
      for (int p = lp_[i]; p < lp_[i + 1]; ++p) y_[static_cast<std::size_t>(li_[static_cast<std::size_t>(p)])] -= lx_[static_cast<std::size_t>(p)] * yi;
      idx.push_back(static_cast<int>(i));
      val.push_back(yi / d_[i]);
    }
  }
  // v (local B order) -> L^-1 P v (factor order), in place through `out`.
  void forward(const double* v, double* out) const {
    for (int r = 0; r < nb_; ++r) out[pinv_[static_cast<std::size_t>(r)]] = v[r];
    for (int i = 0; i < nb_; ++i) {
      const double yi = out[i];
      if (yi == 0) continue;
      for (int p = lp_[static_cast<std::size_t>(i)]; p < lp_[static_cast<std::size_t>(i) + 1]; ++p)
        out[li_[static_cast<std::size_t>(p)]] -= lx_[static_cast<std::size_t>(p)] * yi;
    }
  }
  // t (factor order) -> P^T L^-T t (local B order), t destroyed.
  void backward(double* t, double* out) const {
    for (int i = nb_ - 1; i >= 0; --i) {
      double ti = t[i];
      for (int p = lp_[static_cast<std::size_t>(i)]; p < lp_[static_cast<std::size_t>(i) + 1]; ++p)
        ti -= lx_[static_cast<std::size_t>(p)] * t[li_[static_cast<std::size_t>(p)]];
      t[i] = ti;
    }
    for (int r = 0; r < nb_; ++r) out[r] = t[pinv_[static_cast<std::size_t>(r)]];
  }
  double d(int i) const { return d_[static_cast<std::size_t>(i)]; }

 private:
  // Pushes the not yet marked ancestors of i (up to the root or a marked node) on the pattern stack,
  // in an order where each node comes after its descendants.
  int reach(int i, int mark, int top) {
    int len = 0;
    while (flag_[static_cast<std::size_t>(i)] != mark) {
      stack_[static_cast<std::size_t>(len++)] = i;
      flag_[static_cast<std::size_t>(i)] = mark;
      i = parent_[static_cast<std::size_t>(i)];
      if (i < 0) break;
    }
    while (len > 0) pattern_[static_cast<std::size_t>(--top)] = stack_[static_cast<std::size_t>(--len)];
    return top;
  }
  // Elimination tree and column counts for the order perm (position -> local index); returns nnz(L).
  std::size_t symbolic(const std::vector<int>& perm, const std::vector<int>& colptr, const std::vector<int>& rowind) {
    const std::size_t n = static_cast<std::size_t>(nb_);
    perm_ = perm;
    pinv_.assign(n, 0);
    for (std::size_t k = 0; k < n; ++k) pinv_[static_cast<std::size_t>(perm_[k])] = static_cast<int>(k);
    // The permuted upper triangle by columns; src maps each entry to the caller's value index.
    std::vector<int> count(n + 1, 0);
    for (std::size_t r = 0; r < n; ++r)
      for (int e = colptr[r]; e < colptr[r + 1]; ++e) {
        const int a = pinv_[static_cast<std::size_t>(rowind[static_cast<std::size_t>(e)])], b = pinv_[r];
        ++count[static_cast<std::size_t>(std::max(a, b)) + 1];
      }
    ap_.assign(n + 1, 0);
    for (std::size_t k = 0; k < n; ++k) ap_[k + 1] = ap_[k] + count[k + 1];
    ai_.assign(rowind.size(), 0);
    src_.assign(rowind.size(), 0);
    std::vector<int> next(ap_.begin(), ap_.end() - 1);
    for (std::size_t r = 0; r < n; ++r)
      for (int e = colptr[r]; e < colptr[r + 1]; ++e) {
        const int a = pinv_[static_cast<std::size_t>(rowind[static_cast<std::size_t>(e)])], b = pinv_[r];
        const int q = next[static_cast<std::size_t>(std::max(a, b))]++;
        ai_[static_cast<std::size_t>(q)] = std::min(a, b);
        src_[static_cast<std::size_t>(q)] = e;
      }
    parent_.assign(n, -1);
    lnz_.assign(n, 0);
    std::vector<int> flag(n, -1);
    for (std::size_t k = 0; k < n; ++k) {
      flag[k] = static_cast<int>(k);
      for (int e = ap_[k]; e < ap_[k + 1]; ++e) {
        int i = ai_[static_cast<std::size_t>(e)];
        while (i < static_cast<int>(k) && flag[static_cast<std::size_t>(i)] != static_cast<int>(k)) {
          if (parent_[static_cast<std::size_t>(i)] < 0) parent_[static_cast<std::size_t>(i)] = static_cast<int>(k);
          ++lnz_[static_cast<std::size_t>(i)];
          flag[static_cast<std::size_t>(i)] = static_cast<int>(k);
          i = parent_[static_cast<std::size_t>(i)];
        }
      }
    }
    lp_.assign(n + 1, 0);
    for (std::size_t k = 0; k < n; ++k) lp_[k + 1] = lp_[k] + lnz_[k];
    li_.assign(static_cast<std::size_t>(lp_[n]), 0);
    return li_.size();
  }

  int nb_ = 0;
  std::vector<int> perm_, pinv_, ap_, ai_, src_, parent_, lp_, lnz_, li_, flag_, stack_, pattern_;
  std::vector<int> rowptr_, rowpat_, wpos_;  // L's row patterns and their positions in L's columns
  int mark_ = INT_MAX;                        // the last tree-walk mark used by bounded_row
  std::vector<double> lx_, d_, y_;
};

// The symbolic analyses of the patterns met, most recently used first. A pattern is A_BB's upper
// triangle and the set of bilateral rows coupled to bounded rows.
struct PatternEntry {
  std::uint64_t hash = 0;
  std::vector<int> colptr, rowind;
  std::vector<char> boundary;
  std::unique_ptr<BilateralSolver> solver;  // Cholmod, EigenSimplicial, Dense
  std::unique_ptr<PartialLdl> ldl;          // Ldl
};
constexpr std::size_t kMaxPatterns = 32;

// ODE 0.16.2's memory arena starts with its allocation cursor, its first and its end address.
// dxSolveLCP allocates from the cursor and does not give the memory back (dWorldStep reserves one
// solve's worth per island), so a caller that solves more than once resets the cursor in between.
struct ArenaLayout {
  void* current;
  void* begin;
  void* end;
};

constexpr int kCoulombPlainSolves = 4;
constexpr double kCoulombTolerance = 1e-3;  // relative to 1 N + the cap (exact_lcp.hpp)
constexpr double kCoulombSlipTolerance = 1e-9;  // |w| of a sticking friction row, relative to 1 + |b|
struct CoulombScratch {
  std::vector<double> a, b, lh, cap, bound;
  std::vector<int> fi;
};

// The per-thread workspace: buffers reused from call to call, and the caches.
struct Workspace {
  CholmodContext cholmod;  // before the caches: they free their factors through it
  std::array<std::vector<PatternEntry>, 4> caches;
  std::vector<int> bidx, nidx, local, spec;  // spec: local B indices of speculated two-sided rows
  std::vector<char> kind, boundary;          // kind per row: 0 bounded, 1 bilateral, 2 speculated
  std::vector<std::array<int, 3>> runs;      // B rows in contiguous stretches: local start, global start, length
  std::vector<int> colptr, rowind;
  std::vector<double> values;
  std::vector<double> abn, z;  // A_BN (nb x nn), A_BB^-1 [A_BN | b_B] (nb x (nn + 1)), column-major
  Eigen::MatrixXd g;
  std::vector<int> lrow_ptr, lrow_i;  // L_NB by rows (Ldl)
  std::vector<double> lrow_v, yb, tb, xb, dense;
  std::vector<double> s, s0, pbx, plh, wr, xn;  // the reduced problem (s0: a copy Dantzig leaves intact)
  std::vector<double> plh1;
  std::vector<int> fr, sub;
  // Offline solves: a temporary arena, its size.
  dxWorldProcessMemArena* arena = nullptr;
  std::size_t arena_size = 0;
  ~Workspace() {
    if (arena) dxFreeTemporaryWorldProcessMemArena(arena);
  }
  CoulombScratch coulomb;                    // solve_coulomb
};
Workspace& workspace() {
  thread_local Workspace w;
  return w;
}

std::unique_ptr<BilateralSolver> make_solver(LcpFactorization f, Workspace& ws) {
  switch (f) {
    case LcpFactorization::Cholmod:
      return std::make_unique<CholmodSolver>(&ws.cholmod.c);
    case LcpFactorization::EigenSimplicial:
      return std::make_unique<EigenSimplicialSolver>();
    case LcpFactorization::Dense:
    case LcpFactorization::Ldl:
      break;
  }
  return std::make_unique<DenseSolver>();
}

std::uint64_t pattern_hash(const Workspace& ws) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](int v) { h = (h ^ static_cast<std::uint32_t>(v)) * 1099511628211ull; };
  for (int v : ws.colptr) mix(v);
  for (int v : ws.rowind) mix(v);
  for (char v : ws.boundary) mix(v);
  return h;
}

[[gnu::noinline]] PatternEntry& entry_for_pattern(Workspace& ws, LcpFactorization f, int nb) {
  std::vector<PatternEntry>& cache = ws.caches[static_cast<std::size_t>(f)];
  const std::uint64_t h = pattern_hash(ws);
  for (std::size_t k = 0; k < cache.size(); ++k) {
    PatternEntry& e = cache[k];
    if (e.hash == h && e.colptr == ws.colptr && e.rowind == ws.rowind && e.boundary == ws.boundary) {
      if (k > 0) std::rotate(cache.begin(), cache.begin() + static_cast<std::ptrdiff_t>(k),
                             cache.begin() + static_cast<std::ptrdiff_t>(k) + 1);
      return cache.front();
    }
  }
  ++t_counters.analyses;
  if (cache.size() >= kMaxPatterns) cache.pop_back();
  PatternEntry e;
  e.hash = h;
  e.colptr = ws.colptr;
  e.rowind = ws.rowind;
  e.boundary = ws.boundary;
  if (f == LcpFactorization::Ldl) {
    e.ldl = std::make_unique<PartialLdl>();
    e.ldl->analyze(nb, e.colptr, e.rowind, e.boundary);
  } else {
    e.solver = make_solver(f, ws);
    e.solver->analyze(nb, e.colptr, e.rowind);
  }
  cache.insert(cache.begin(), std::move(e));
  return cache.front();
}

enum class Outcome { Fast, Shape, Factorization, Speculation };

// Splits the rows: bilateral (lo = -inf, hi = +inf, no friction index) and, if `speculate`, the
// two-sided rows with finite bounds (lo < 0 < hi, no friction index: the drives' motor rows, whose
// torque cap is rarely reached) go into B; the rest (contacts, friction, stops) into N. False if
// the fast path cannot take the problem.
[[gnu::noinline]] bool classify(Workspace& ws, int n, const double* pairslh, const int* findex, bool speculate) {
  ws.bidx.clear();
  ws.nidx.clear();
  ws.spec.clear();
  ws.local.resize(static_cast<std::size_t>(n));
  ws.kind.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double lo = pairslh[2 * i], hi = pairslh[2 * i + 1];
    const bool friction = findex && findex[i] >= 0;
    char kind = 0;
    if (!friction && lo == -dInfinity && hi == dInfinity) kind = 1;
    else if (speculate && !friction && lo < 0 && hi > 0) kind = 2;
    ws.kind[static_cast<std::size_t>(i)] = kind;
    std::vector<int>& set = kind ? ws.bidx : ws.nidx;
    ws.local[static_cast<std::size_t>(i)] = static_cast<int>(set.size());
    if (kind == 2) ws.spec.push_back(static_cast<int>(ws.bidx.size()));
    set.push_back(i);
  }
  if (ws.bidx.size() == ws.spec.size()) return false;  // no bilateral rows
  ws.runs.clear();
  for (std::size_t r = 0; r < ws.bidx.size(); ++r) {
    if (ws.runs.empty() || ws.runs.back()[1] + ws.runs.back()[2] != ws.bidx[r])
      ws.runs.push_back({static_cast<int>(r), ws.bidx[r], 0});
    ++ws.runs.back()[2];
  }
  const int nn = static_cast<int>(ws.nidx.size());
  ws.fr.resize(static_cast<std::size_t>(nn));
  for (int j = 0; j < nn; ++j) {
    const int fi = findex ? findex[ws.nidx[static_cast<std::size_t>(j)]] : -1;
    if (fi >= n || (fi >= 0 && ws.kind[static_cast<std::size_t>(fi)])) return false;  // friction on a B row
    ws.fr[static_cast<std::size_t>(j)] = fi >= 0 ? ws.local[static_cast<std::size_t>(fi)] : -1;
  }
  return true;
}

// ODE's Dantzig (n rows, A's lower triangle with row stride nskip, b and x interleaved in pairsbx,
// lo and hi in pairslh) made consistent with the friction pyramid (exact_lcp.hpp,
// kCoulombMaxSolves): solve; while the answer is no solution with the pyramid (a friction row above
// |mu x_n|, mu its hi, or one below it that slides), solve the original problem again with every
// friction row bounded by +-|mu x_n| of the last answer and no friction index. Dantzig may
// overwrite A, b, the bounds and the friction indices, so the originals are kept in `s`. Counts in
// t_counters.
void solve_coulomb(dxWorldProcessMemArena* arena, OdeSolveLcp dantzig, unsigned n, double* A, unsigned nskip,
                   double* pairsbx, double* w, unsigned nub, double* pairslh, int* findex, CoulombScratch& s) {
  const std::size_t nz = n, len = nz * nskip;
  bool friction = false;
  for (std::size_t i = 0; findex && i < nz && !friction; ++i) friction = findex[i] >= 0;
  if (!friction) {
    dantzig(arena, n, A, pairsbx, w, nub, pairslh, findex);
    return;
  }
  s.a.assign(A, A + len);
  s.b.resize(nz);
  for (std::size_t i = 0; i < nz; ++i) s.b[i] = pairsbx[2 * i];
  s.lh.assign(pairslh, pairslh + 2 * nz);
  s.fi.assign(findex, findex + nz);
  s.cap.resize(nz);
  auto* cursor = &reinterpret_cast<ArenaLayout*>(arena)->current;
  void* const mark = *cursor;
  dantzig(arena, n, A, pairsbx, w, nub, pairslh, findex);
  *cursor = mark;
  // The caps |mu x_n| of the answer in pairsbx; true unless it is a solution of the LCP with the
  // pyramid (within the tolerance): no friction row above its cap, and every friction row that
  // slides (w = (A x - b) != 0 on it) at its cap, not below it (the caps it was solved with may be
  // stale in either direction).
  auto outside = [&] {
    bool out = false;
    for (std::size_t i = 0; i < nz; ++i) {
      if (s.fi[i] < 0) continue;
      const double cap = std::abs(s.lh[2 * i + 1] * pairsbx[2 * static_cast<std::size_t>(s.fi[i]) + 1]);
      s.cap[i] = std::isfinite(cap) ? cap : 0.0;  // every cap: the next bounds
      if (out) continue;
      const double xf = std::abs(pairsbx[2 * i + 1]), tol = kCoulombTolerance * (1.0 + s.cap[i]);
      if (xf > s.cap[i] + tol) {
        out = true;
      } else if (xf < s.cap[i] - tol) {
        // below its cap: it must stick (w = 0); A's row i from its lower triangle and column i
        double wi = -s.b[i];
        for (std::size_t j = 0; j <= i; ++j) wi += s.a[i * nskip + j] * pairsbx[2 * j + 1];
        for (std::size_t j = i + 1; j < nz; ++j) wi += s.a[j * nskip + i] * pairsbx[2 * j + 1];
        out = std::abs(wi) > kCoulombSlipTolerance * (1.0 + std::abs(s.b[i]));
      }
    }
    return out;
  };
  if (!outside()) {
    std::copy(s.fi.begin(), s.fi.end(), findex);
    return;
  }
  ++t_counters.coulomb_corrected;
  s.bound.assign(nz, 0.0);
  bool converged = false;
  for (int k = 0; k < kCoulombMaxSolves && !converged; ++k) {
    std::copy(s.a.begin(), s.a.end(), A);
    for (std::size_t i = 0; i < nz; ++i) {
      pairsbx[2 * i] = s.b[i];
      pairsbx[2 * i + 1] = 0;
      const bool fr = s.fi[i] >= 0;
      // the caps of the last answer; from the fifth solve on, halfway from the last bounds to them
      // (an impact can make the plain iteration alternate between two answers)
      if (fr) s.bound[i] = k < kCoulombPlainSolves ? s.cap[i] : 0.5 * (s.bound[i] + s.cap[i]);
      pairslh[2 * i] = fr ? -s.bound[i] : s.lh[2 * i];
      pairslh[2 * i + 1] = fr ? s.bound[i] : s.lh[2 * i + 1];
    }
    ++t_counters.coulomb_solves;
    dantzig(arena, n, A, pairsbx, w, nub, pairslh, nullptr);
    *cursor = mark;
    converged = !outside();
  }
  if (!converged) {
    // Still no Coulomb solution: the friction is clipped to the caps of the last normals, so that
    // the force is admissible (Coulomb's choice between sticking and sliding is then approximate).
    ++t_counters.coulomb_unconverged;
    for (std::size_t i = 0; i < nz; ++i)
      if (s.fi[i] >= 0) pairsbx[2 * i + 1] = std::clamp(pairsbx[2 * i + 1], -s.cap[i], s.cap[i]);
  }
  std::copy(s.lh.begin(), s.lh.end(), pairslh);  // the caller's bounds and friction indices as they came
  std::copy(s.fi.begin(), s.fi.end(), findex);
}

// A_BB's pattern and values: its upper triangle by columns = ODE's lower triangle by rows.
[[gnu::noinline]] void gather_bb(Workspace& ws, const double* A, unsigned nskip) {
  const int nb = static_cast<int>(ws.bidx.size());
  const std::size_t nbz = static_cast<std::size_t>(nb);
  ws.colptr.resize(nbz + 1);
  ws.rowind.resize(nbz * (nbz + 1) / 2);
  ws.values.resize(ws.rowind.size());
  int* ri = ws.rowind.data();
  double* va = ws.values.data();
  std::size_t cnt = 0;
  for (int r = 0; r < nb; ++r) {
    const double* row = A + static_cast<std::size_t>(ws.bidx[static_cast<std::size_t>(r)]) * nskip;
    ws.colptr[static_cast<std::size_t>(r)] = static_cast<int>(cnt);
    for (int c = 0; c < r; ++c) {  // branch-free compaction of the nonzeros
      const double v = row[ws.bidx[static_cast<std::size_t>(c)]];
      ri[cnt] = c;
      va[cnt] = v;
      cnt += v != 0;
    }
    ri[cnt] = r;
    va[cnt] = row[ws.bidx[static_cast<std::size_t>(r)]];
    ++cnt;
  }
  ws.colptr[nbz] = static_cast<int>(cnt);
  ws.rowind.resize(cnt);
  ws.values.resize(cnt);
}

// The most recently used pattern, if A_BB still has exactly that pattern (each row's count of
// nonzeros matches and each of the pattern's entries is nonzero); its values then land in ws.values.
[[gnu::noinline]] PatternEntry* try_last_pattern(Workspace& ws, LcpFactorization f, const double* A, unsigned nskip) {
  std::vector<PatternEntry>& cache = ws.caches[static_cast<std::size_t>(f)];
  if (cache.empty()) return nullptr;
  PatternEntry& e = cache.front();
  const int nb = static_cast<int>(ws.bidx.size());
  if (e.colptr.size() != static_cast<std::size_t>(nb) + 1 || e.boundary != ws.boundary) return nullptr;
  ws.values.resize(e.rowind.size());
  for (int r = 0; r < nb; ++r) {
    const double* row = A + static_cast<std::size_t>(ws.bidx[static_cast<std::size_t>(r)]) * nskip;
    int cnt = 0;
    for (const auto& run : ws.runs) {  // contiguous stretches of B rows: the count vectorizes
      if (run[0] >= r) break;
      const double* src = row + run[1];
      const int m = std::min(run[2], r - run[0]);
      for (int q = 0; q < m; ++q) cnt += src[q] != 0;
    }
    const int e0 = e.colptr[static_cast<std::size_t>(r)], e1 = e.colptr[static_cast<std::size_t>(r) + 1];
    if (cnt != e1 - e0 - 1) return nullptr;
    bool nonzero = true;
    for (int k = e0; k < e1; ++k) {
      const double v = row[ws.bidx[static_cast<std::size_t>(e.rowind[static_cast<std::size_t>(k)])]];
      ws.values[static_cast<std::size_t>(k)] = v;
      nonzero &= v != 0 || k == e1 - 1;
    }
    if (!nonzero) return nullptr;
  }
  return &e;
}

// A_BN densely by columns, and the boundary flags (B rows coupled to any N row).
[[gnu::noinline]] void gather_bn(Workspace& ws, const double* A, unsigned nskip) {
  const int nb = static_cast<int>(ws.bidx.size()), nn = static_cast<int>(ws.nidx.size());
  const std::size_t nbz = static_cast<std::size_t>(nb);
  ws.abn.resize(nbz * static_cast<std::size_t>(nn));
  ws.boundary.assign(nbz, 0);
  for (int j = 0; j < nn; ++j) {
    const int gi = ws.nidx[static_cast<std::size_t>(j)];
    const double* rowi = A + static_cast<std::size_t>(gi) * nskip;
    double* col = ws.abn.data() + static_cast<std::size_t>(j) * nbz;
    for (int r = 0; r < nb; ++r) {
      const int gb = ws.bidx[static_cast<std::size_t>(r)];
      const double v = gb < gi ? rowi[gb] : A[static_cast<std::size_t>(gb) * nskip + static_cast<std::size_t>(gi)];
      col[r] = v;
      ws.boundary[static_cast<std::size_t>(r)] |= v != 0;
    }
  }
}

// The elimination of B for the generic factorizations: Z = A_BB^-1 [A_BN | b_B], S = A_NN - A_NB Z_N.
bool eliminate_generic(Workspace& ws, BilateralSolver& solver, const double* A, unsigned nskip, const double* pairsbx) {
  if (!solver.factorize(ws.values.data())) return false;
  const int nb = static_cast<int>(ws.bidx.size()), nn = static_cast<int>(ws.nidx.size());
  const std::size_t nbz = static_cast<std::size_t>(nb);
  ws.z.resize(nbz * static_cast<std::size_t>(nn + 1));
  std::copy(ws.abn.begin(), ws.abn.end(), ws.z.begin());
  for (int r = 0; r < nb; ++r)
    ws.z[static_cast<std::size_t>(nn) * nbz + static_cast<std::size_t>(r)] = pairsbx[2 * ws.bidx[static_cast<std::size_t>(r)]];
  solver.solve(ws.z.data(), nn + 1);
  const Eigen::Map<const Eigen::MatrixXd> abn(ws.abn.data(), nb, nn), z(ws.z.data(), nb, nn + 1);
  ws.g.noalias() = abn.transpose() * z;
  const int nskr = dPAD(nn);
  for (int j = 0; j < nn; ++j) {
    const int gj = ws.nidx[static_cast<std::size_t>(j)];
    const double* rowj = A + static_cast<std::size_t>(gj) * nskip;
    double* srow = ws.s.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(nskr);
    for (int k = 0; k <= j; ++k) srow[k] = rowj[ws.nidx[static_cast<std::size_t>(k)]] - ws.g(j, k);
    ws.pbx[2 * static_cast<std::size_t>(j)] = pairsbx[2 * gj] - ws.g(j, nn);
  }
  return true;
}
// x_B = z_b - Z_N x_N (local B order).
void back_generic(Workspace& ws, const double* xn, double* xb) {
  const int nb = static_cast<int>(ws.bidx.size()), nn = static_cast<int>(ws.nidx.size());
  const Eigen::Map<const Eigen::MatrixXd> z(ws.z.data(), nb, nn + 1);
  const Eigen::Map<const Eigen::VectorXd> x(xn, nn);
  Eigen::Map<Eigen::VectorXd>(xb, nb).noalias() = z.col(nn) - z.leftCols(nn) * x;
}

// The elimination with PartialLdl: L_NB row by row, y = L^-1 P b_B, S = A_NN - L_NB D L_NB^T,
// r = b_N - L_NB y.
[[gnu::noinline]] bool eliminate_ldl(Workspace& ws, PartialLdl& ldl, const double* A, unsigned nskip, const double* pairsbx) {
  if (!ldl.factorize(ws.values.data())) return false;
  const int nb = static_cast<int>(ws.bidx.size()), nn = static_cast<int>(ws.nidx.size());
  const std::size_t nbz = static_cast<std::size_t>(nb);
  ws.lrow_ptr.assign(1, 0);
  ws.lrow_i.clear();
  ws.lrow_v.clear();
  for (int j = 0; j < nn; ++j) {
    ldl.bounded_row(ws.abn.data() + static_cast<std::size_t>(j) * nbz, ws.lrow_i, ws.lrow_v);
    ws.lrow_ptr.push_back(static_cast<int>(ws.lrow_i.size()));
  }
  ws.yb.resize(nbz);
  ws.tb.resize(nbz);
  for (int r = 0; r < nb; ++r) ws.tb[static_cast<std::size_t>(r)] = pairsbx[2 * ws.bidx[static_cast<std::size_t>(r)]];
  ldl.forward(ws.tb.data(), ws.yb.data());
  const int nskr = dPAD(nn);
  ws.dense.assign(nbz, 0.0);
  for (int j = 0; j < nn; ++j) {
    const int gj = ws.nidx[static_cast<std::size_t>(j)];
    const double* rowj = A + static_cast<std::size_t>(gj) * nskip;
    double* srow = ws.s.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(nskr);
    const int q0 = ws.lrow_ptr[static_cast<std::size_t>(j)], q1 = ws.lrow_ptr[static_cast<std::size_t>(j) + 1];
    double rj = pairsbx[2 * gj];
    for (int q = q0; q < q1; ++q) {
      const int i = ws.lrow_i[static_cast<std::size_t>(q)];
      const double l = ws.lrow_v[static_cast<std::size_t>(q)];
      ws.dense[static_cast<std::size_t>(i)] = l * ldl.d(i);
      rj -= l * ws.yb[static_cast<std::size_t>(i)];
    }
    for (int k = 0; k <= j; ++k) {
      double acc = rowj[ws.nidx[static_cast<std::size_t>(k)]];
      for (int q = ws.lrow_ptr[static_cast<std::size_t>(k)]; q < ws.lrow_ptr[static_cast<std::size_t>(k) + 1]; ++q)
        acc -= ws.dense[static_cast<std::size_t>(ws.lrow_i[static_cast<std::size_t>(q)])] * ws.lrow_v[static_cast<std::size_t>(q)];
      srow[k] = acc;
    }
    for (int q = q0; q < q1; ++q) ws.dense[static_cast<std::size_t>(ws.lrow_i[static_cast<std::size_t>(q)])] = 0;
    ws.pbx[2 * static_cast<std::size_t>(j)] = rj;
  }
  return true;
}
// x_B = P^T L^-T (D^-1 y - L_NB^T x_N) (local B order).
[[gnu::noinline]] void back_ldl(Workspace& ws, const PartialLdl& ldl, const double* xn, double* xb) {
  const int nb = static_cast<int>(ws.bidx.size()), nn = static_cast<int>(ws.nidx.size());
  for (int i = 0; i < nb; ++i) ws.tb[static_cast<std::size_t>(i)] = ws.yb[static_cast<std::size_t>(i)] / ldl.d(i);
  for (int j = 0; j < nn; ++j) {
    const double xj = xn[j];
    if (xj == 0) continue;
    for (int q = ws.lrow_ptr[static_cast<std::size_t>(j)]; q < ws.lrow_ptr[static_cast<std::size_t>(j) + 1]; ++q)
      ws.tb[static_cast<std::size_t>(ws.lrow_i[static_cast<std::size_t>(q)])] -= ws.lrow_v[static_cast<std::size_t>(q)] * xj;
  }
  ldl.backward(ws.tb.data(), xb);
}

// True if every speculated row of x_B (local order) lies within its bounds.
bool speculation_holds(const Workspace& ws, const double* xb, const double* pairslh) {
  for (int r : ws.spec) {
    const int g = ws.bidx[static_cast<std::size_t>(r)];
    const double x = xb[r];
    if (!(x >= pairslh[2 * g] && x <= pairslh[2 * g + 1])) return false;
  }
  return true;
}

// One attempt with the current classification.
Outcome solve_partition(Workspace& ws, dxWorldProcessMemArena* arena, OdeSolveLcp dantzig, const double* A,
                        unsigned nskip, double* pairsbx, double* outer_w, const double* pairslh, const int* findex,
                        LcpFactorization f) {
  const int nb = static_cast<int>(ws.bidx.size()), nn = static_cast<int>(ws.nidx.size());
  gather_bn(ws, A, nskip);
  PatternEntry* cached = try_last_pattern(ws, f, A, nskip);
  if (!cached) gather_bb(ws, A, nskip);
  PatternEntry& entry = cached ? *cached : entry_for_pattern(ws, f, nb);
  const std::size_t nskr = static_cast<std::size_t>(std::max(dPAD(nn), 1));
  ws.s.resize(static_cast<std::size_t>(nn) * nskr);
  ws.pbx.resize(2 * static_cast<std::size_t>(nn));
  ws.plh.resize(2 * static_cast<std::size_t>(nn));
  ws.wr.resize(static_cast<std::size_t>(nn));
  ws.xn.resize(static_cast<std::size_t>(nn));
  ws.xb.resize(static_cast<std::size_t>(nb));
  const bool ok = entry.ldl ? eliminate_ldl(ws, *entry.ldl, A, nskip, pairsbx)
                            : eliminate_generic(ws, *entry.solver, A, nskip, pairsbx);
  if (!ok) return Outcome::Factorization;
  auto back = [&](const double* xn, double* xb) {
    if (entry.ldl) back_ldl(ws, *entry.ldl, xn, xb);
    else back_generic(ws, xn, xb);
  };
  auto load_bounds = [&](const std::vector<int>& rows, double* plh) {
    for (std::size_t j = 0; j < rows.size(); ++j) {
      const int g = ws.nidx[static_cast<std::size_t>(rows[j])];
      plh[2 * j] = pairslh[2 * g];
      plh[2 * j + 1] = pairslh[2 * g + 1];
    }
  };
  bool friction = false;
  for (int j = 0; j < nn; ++j) friction |= ws.fr[static_cast<std::size_t>(j)] >= 0;
  if (!ws.spec.empty() && friction) {
    // ODE's Dantzig sets the friction bounds from the normal impulses of the problem without the
    // friction rows; the speculation must hold there too. Solve that sub-problem (its rows of S).
    ws.sub.clear();
    for (int j = 0; j < nn; ++j)
      if (ws.fr[static_cast<std::size_t>(j)] < 0) ws.sub.push_back(j);
    const std::size_t m = ws.sub.size(), msk = static_cast<std::size_t>(std::max(dPAD(static_cast<int>(m)), 1));
    ws.s0.resize(m * msk);
    std::vector<double>& pbx1 = ws.dense;  // free at this point
    pbx1.assign(2 * m, 0.0);
    std::vector<double>& plh1 = ws.plh1;
    plh1.resize(2 * m);
    for (std::size_t a = 0; a < m; ++a) {
      const std::size_t ja = static_cast<std::size_t>(ws.sub[a]);
      for (std::size_t c = 0; c <= a; ++c) ws.s0[a * msk + c] = ws.s[ja * nskr + static_cast<std::size_t>(ws.sub[c])];
      pbx1[2 * a] = ws.pbx[2 * ja];
    }
    load_bounds(ws.sub, plh1.data());
    if (m > 0) dantzig(arena, static_cast<unsigned>(m), ws.s0.data(), pbx1.data(), nullptr, 0, plh1.data(), nullptr);
    std::fill(ws.xn.begin(), ws.xn.end(), 0.0);
    for (std::size_t a = 0; a < m; ++a) ws.xn[static_cast<std::size_t>(ws.sub[a])] = pbx1[2 * a + 1];
    back(ws.xn.data(), ws.xb.data());
    if (!speculation_holds(ws, ws.xb.data(), pairslh)) return Outcome::Speculation;
  }
  // The reduced problem: S x_N = r + w_N within N's bounds, friction indices remapped.
  for (int j = 0; j < nn; ++j) ws.pbx[2 * static_cast<std::size_t>(j) + 1] = 0;
  for (int j = 0; j < nn; ++j) {
    const int g = ws.nidx[static_cast<std::size_t>(j)];
    ws.plh[2 * static_cast<std::size_t>(j)] = pairslh[2 * g];
    ws.plh[2 * static_cast<std::size_t>(j) + 1] = pairslh[2 * g + 1];
  }
  if (nn > 0)
    solve_coulomb(arena, dantzig, static_cast<unsigned>(nn), ws.s.data(), static_cast<unsigned>(nskr), ws.pbx.data(),
                  outer_w ? ws.wr.data() : nullptr, 0, ws.plh.data(), findex ? ws.fr.data() : nullptr, ws.coulomb);
  for (int j = 0; j < nn; ++j) ws.xn[static_cast<std::size_t>(j)] = ws.pbx[2 * static_cast<std::size_t>(j) + 1];
  back(ws.xn.data(), ws.xb.data());
  if (!speculation_holds(ws, ws.xb.data(), pairslh)) return Outcome::Speculation;
  for (int j = 0; j < nn; ++j) {
    const int g = ws.nidx[static_cast<std::size_t>(j)];
    pairsbx[2 * g + 1] = ws.xn[static_cast<std::size_t>(j)];
    if (outer_w) outer_w[g] = ws.wr[static_cast<std::size_t>(j)];
  }
  for (int r = 0; r < nb; ++r) {
    const int g = ws.bidx[static_cast<std::size_t>(r)];
    pairsbx[2 * g + 1] = ws.xb[static_cast<std::size_t>(r)];
    if (outer_w) outer_w[g] = 0;
  }
  return Outcome::Fast;
}

// The fast path. Reads A (lower triangle, row stride nskip), b and the bounds; on Outcome::Fast
// writes x into pairsbx (and w where asked); otherwise leaves every argument untouched. Tries the
// drives' rows in B first and, if one of them would leave its bounds, solves again with them in N.
Outcome solve_fast(dxWorldProcessMemArena* arena, OdeSolveLcp dantzig, unsigned n, const double* A, unsigned nskip,
                   double* pairsbx, double* outer_w, const double* pairslh, const int* findex, LcpFactorization f) {
  Workspace& ws = workspace();
  if (!classify(ws, static_cast<int>(n), pairslh, findex, true)) return Outcome::Shape;
  const bool speculated = !ws.spec.empty();
  Outcome out = solve_partition(ws, arena, dantzig, A, nskip, pairsbx, outer_w, pairslh, findex, f);
  if (out == Outcome::Speculation || (speculated && out == Outcome::Factorization)) {
    ++t_counters.respeculated;
    if (!classify(ws, static_cast<int>(n), pairslh, findex, false)) return Outcome::Shape;
    out = solve_partition(ws, arena, dantzig, A, nskip, pairsbx, outer_w, pairslh, findex, f);
  }
  return out;
}

void record(unsigned n, const double* A, const double* pairsbx, unsigned nub, const double* pairslh, const int* findex) {
  if (!t_record) return;
  LcpProblem p;
  p.n = static_cast<int>(n);
  p.nub = static_cast<int>(nub);
  const std::size_t nz = n, nskip = static_cast<std::size_t>(dPAD(static_cast<int>(n)));
  p.A.resize(nz * nz);
  for (std::size_t i = 0; i < nz; ++i)
    for (std::size_t j = 0; j <= i; ++j) p.A[i * nz + j] = p.A[j * nz + i] = A[i * nskip + j];
  p.b.resize(nz);
  p.lo.resize(nz);
  p.hi.resize(nz);
  for (std::size_t i = 0; i < nz; ++i) {
    p.b[i] = pairsbx[2 * i];
    p.lo[i] = pairslh[2 * i];
    p.hi[i] = pairslh[2 * i + 1];
  }
  if (findex) p.findex.assign(findex, findex + n);
  const LcpSink sink = t_record;  // the sink may stop the recording
  sink(p);
}

// A temporary arena for offline solves (ArenaLayout above); a fresh arena's cursor is null until
// reset (which is inline in ODE).
dxWorldProcessMemArena* offline_arena(std::size_t n) {
  Workspace& ws = workspace();
  const std::size_t need = dxEstimateSolveLCPMemoryReq(static_cast<unsigned>(n), false) + 4096;
  if (!ws.arena || ws.arena_size < need) {
    if (ws.arena) dxFreeTemporaryWorldProcessMemArena(ws.arena);
    ws.arena = dxAllocateTemporaryWorldProcessMemArena(need, nullptr, nullptr);
    ws.arena_size = need;
    if (!ws.arena) throw std::bad_alloc();
    auto* view = reinterpret_cast<ArenaLayout*>(ws.arena);
    if (view->current != nullptr || !view->begin ||
        static_cast<char*>(view->end) - static_cast<char*>(view->begin) < static_cast<std::ptrdiff_t>(need))
      throw std::runtime_error("exact LCP: ODE's memory arena does not have the 0.16.2 layout");
  }
  auto* view = reinterpret_cast<ArenaLayout*>(ws.arena);
  view->current = view->begin;
  return ws.arena;
}

struct PackedProblem {
  std::vector<double> A, pbx, plh;
  std::vector<int> findex;
  unsigned nskip = 0;
  explicit PackedProblem(const LcpProblem& p) {
    const std::size_t n = static_cast<std::size_t>(p.n);
    nskip = static_cast<unsigned>(dPAD(p.n));
    A.assign(n * nskip, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j <= i; ++j) A[i * nskip + j] = p.A[i * n + j];
    pbx.resize(2 * n);
    plh.resize(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      pbx[2 * i] = p.b[i];
      pbx[2 * i + 1] = 0;
      plh[2 * i] = p.lo[i];
      plh[2 * i + 1] = p.hi[i];
    }
    findex = p.findex;
  }
  std::vector<double> x() const {
    std::vector<double> out(pbx.size() / 2);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = pbx[2 * i + 1];
    return out;
  }
};

}  // namespace

LcpCounters& LcpCounters::operator+=(const LcpCounters& o) {
  calls += o.calls;
  exact_calls += o.exact_calls;
  fast += o.fast;
  fallbacks += o.fallbacks;
  fallback_unavailable += o.fallback_unavailable;
  fallback_shape += o.fallback_shape;
  fallback_factorization += o.fallback_factorization;
  analyses += o.analyses;
  respeculated += o.respeculated;
  coulomb_corrected += o.coulomb_corrected;
  coulomb_solves += o.coulomb_solves;
  coulomb_unconverged += o.coulomb_unconverged;
  seconds += o.seconds;
  exact_seconds += o.exact_seconds;
  return *this;
}
LcpCounters lcp_counters() { return t_counters; }
void reset_lcp_counters() { t_counters = LcpCounters{}; }

ExactLcpScope::ExactLcpScope(bool on) : saved_(t_exact) { t_exact = on; }
ExactLcpScope::~ExactLcpScope() { t_exact = saved_; }

bool exact_lcp_available(std::string* why) {
  const Availability& a = availability();
  if (why) *why = a.why;
  return a.ok;
}

LcpFactorization default_lcp_factorization() { return LcpFactorization::Ldl; }
void set_lcp_factorization(LcpFactorization f) { t_factorization = f; }
LcpFactorization lcp_factorization() { return t_factorization; }

void record_lcps(LcpSink sink) { t_record = std::move(sink); }

std::vector<double> solve_lcp_ode(const LcpProblem& p) {
  PackedProblem q(p);
  original_solver()(offline_arena(static_cast<std::size_t>(p.n)), static_cast<unsigned>(p.n), q.A.data(), q.pbx.data(),
                    nullptr, static_cast<unsigned>(p.nub), q.plh.data(), q.findex.empty() ? nullptr : q.findex.data());
  return q.x();
}

bool solve_lcp_exact(const LcpProblem& p, LcpFactorization f, std::vector<double>& x) {
  PackedProblem q(p);
  dxWorldProcessMemArena* arena = offline_arena(static_cast<std::size_t>(p.n));
  const OdeSolveLcp ode = original_solver();
  int* fi = q.findex.empty() ? nullptr : q.findex.data();
  const bool fast = solve_fast(arena, ode, static_cast<unsigned>(p.n), q.A.data(), q.nskip, q.pbx.data(), nullptr,
                               q.plh.data(), fi, f) == Outcome::Fast;
  if (!fast) {
    PackedProblem r(p);  // the fast path may have left its arguments changed
    solve_coulomb(arena, ode, static_cast<unsigned>(p.n), r.A.data(), r.nskip, r.pbx.data(), nullptr,
                  static_cast<unsigned>(p.nub), r.plh.data(), r.findex.empty() ? nullptr : r.findex.data(),
                  workspace().coulomb);
    x = r.x();
    return false;
  }
  x = q.x();
  return fast;
}

std::vector<double> solve_lcp_coulomb(const LcpProblem& p) {
  PackedProblem q(p);
  solve_coulomb(offline_arena(static_cast<std::size_t>(p.n)), original_solver(), static_cast<unsigned>(p.n), q.A.data(),
                q.nskip, q.pbx.data(), nullptr, static_cast<unsigned>(p.nub), q.plh.data(),
                q.findex.empty() ? nullptr : q.findex.data(), workspace().coulomb);
  return q.x();
}

double friction_excess(const LcpProblem& p, const std::vector<double>& x) {
  double e = 0;
  for (std::size_t i = 0; i < p.findex.size() && i < x.size(); ++i)
    if (p.findex[i] >= 0)
      e = std::max(e, std::abs(x[i]) - std::abs(p.hi[i] * x[static_cast<std::size_t>(p.findex[i])]));
  return e;
}

}  // namespace nw::model

void dxSolveLCP(dxWorldProcessMemArena* arena, unsigned n, dReal* A, dReal* pairsbx, dReal* w, unsigned nub,
                dReal* pairslh, int* findex) {
  using namespace nw::model;
  const auto t0 = Clock::now();
  LcpCounters& k = t_counters;
  ++k.calls;
  record(n, A, pairsbx, nub, pairslh, findex);
  const Availability& a = availability();
  const OdeSolveLcp ode = original_solver();
  bool exact = t_exact;
  if (exact) {
    ++k.exact_calls;
    Outcome out = Outcome::Shape;
    if (!a.ok) {
      warn_unavailable_once();
      ++k.fallback_unavailable;
    } else {
      out = solve_fast(arena, ode, n, A, static_cast<unsigned>(dPAD(static_cast<int>(n))), pairsbx, w, pairslh, findex,
                       t_factorization);
      if (out == Outcome::Shape) ++k.fallback_shape;
      if (out == Outcome::Factorization) ++k.fallback_factorization;
    }
    if (out == Outcome::Fast) {
      ++k.fast;
    } else {
      ++k.fallbacks;
      if (a.ok)  // the pyramid's fixed point reads ODE 0.16.2's argument layout
        solve_coulomb(arena, ode, n, A, static_cast<unsigned>(dPAD(static_cast<int>(n))), pairsbx, w, nub, pairslh,
                      findex, workspace().coulomb);
      else
        ode(arena, n, A, pairsbx, w, nub, pairslh, findex);
    }
  } else {
    ode(arena, n, A, pairsbx, w, nub, pairslh, findex);
  }
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  k.seconds += s;
  if (exact) k.exact_seconds += s;
}
