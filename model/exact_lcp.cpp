#include "model/exact_lcp.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <chrono>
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
thread_local LcpFactorization t_factorization = LcpFactorization::Dense;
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

// The symbolic analyses of the patterns met, most recently used first.
struct PatternEntry {
  std::uint64_t hash = 0;
  std::vector<int> colptr, rowind;
  std::unique_ptr<BilateralSolver> solver;
};
constexpr std::size_t kMaxPatterns = 32;

// The per-thread workspace: buffers reused from call to call, and the caches.
struct Workspace {
  CholmodContext cholmod;  // before the caches: they free their factors through it
  std::array<std::vector<PatternEntry>, 3> caches;
  std::vector<int> bidx, nidx, local;
  std::vector<char> bilateral;
  std::vector<int> colptr, rowind;
  std::vector<double> values;
  std::vector<double> abn, z;  // A_BN (nb x nn), then A_BB^-1 [A_BN | b_B] (nb x (nn + 1)), column-major
  Eigen::MatrixXd g;           // A_NB A_BB^-1 [A_BN | b_B]
  std::vector<double> s, pbx, plh, wr;
  std::vector<int> fr;
  // Offline solves: a temporary arena, its size.
  dxWorldProcessMemArena* arena = nullptr;
  std::size_t arena_size = 0;
  ~Workspace() {
    if (arena) dxFreeTemporaryWorldProcessMemArena(arena);
  }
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
      break;
  }
  return std::make_unique<DenseSolver>();
}

std::uint64_t pattern_hash(const std::vector<int>& colptr, const std::vector<int>& rowind) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](int v) { h = (h ^ static_cast<std::uint32_t>(v)) * 1099511628211ull; };
  for (int v : colptr) mix(v);
  for (int v : rowind) mix(v);
  return h;
}

BilateralSolver& solver_for_pattern(Workspace& ws, LcpFactorization f, int nb) {
  std::vector<PatternEntry>& cache = ws.caches[static_cast<std::size_t>(f)];
  const std::uint64_t h = pattern_hash(ws.colptr, ws.rowind);
  for (std::size_t k = 0; k < cache.size(); ++k) {
    PatternEntry& e = cache[k];
    if (e.hash == h && e.colptr == ws.colptr && e.rowind == ws.rowind) {
      if (k > 0) std::rotate(cache.begin(), cache.begin() + static_cast<std::ptrdiff_t>(k),
                             cache.begin() + static_cast<std::ptrdiff_t>(k) + 1);
      return *cache.front().solver;
    }
  }
  ++t_counters.analyses;
  if (cache.size() >= kMaxPatterns) cache.pop_back();
  PatternEntry e;
  e.hash = h;
  e.colptr = ws.colptr;
  e.rowind = ws.rowind;
  e.solver = make_solver(f, ws);
  e.solver->analyze(nb, e.colptr, e.rowind);
  cache.insert(cache.begin(), std::move(e));
  return *cache.front().solver;
}

enum class Outcome { Fast, Shape, Factorization };

// The fast path. Reads A (lower triangle, row stride nskip), b and the bounds; on Outcome::Fast
// writes x into pairsbx (and w where asked); otherwise leaves every argument untouched.
Outcome solve_fast(dxWorldProcessMemArena* arena, OdeSolveLcp dantzig, unsigned n_, const double* A, unsigned nskip,
                   double* pairsbx, double* outer_w, const double* pairslh, const int* findex, LcpFactorization f) {
  Workspace& ws = workspace();
  const int n = static_cast<int>(n_);
  ws.bidx.clear();
  ws.nidx.clear();
  ws.local.resize(static_cast<std::size_t>(n));
  ws.bilateral.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double lo = pairslh[2 * i], hi = pairslh[2 * i + 1];
    const bool bil = lo == -dInfinity && hi == dInfinity && (!findex || findex[i] < 0);
    ws.bilateral[static_cast<std::size_t>(i)] = bil;
    std::vector<int>& set = bil ? ws.bidx : ws.nidx;
    ws.local[static_cast<std::size_t>(i)] = static_cast<int>(set.size());
    set.push_back(i);
  }
  const int nb = static_cast<int>(ws.bidx.size()), nn = static_cast<int>(ws.nidx.size());
  if (nb == 0) return Outcome::Shape;
  ws.fr.resize(static_cast<std::size_t>(nn));
  for (int j = 0; j < nn; ++j) {
    const int fi = findex ? findex[ws.nidx[static_cast<std::size_t>(j)]] : -1;
    if (fi >= n || (fi >= 0 && ws.bilateral[static_cast<std::size_t>(fi)])) return Outcome::Shape;
    ws.fr[static_cast<std::size_t>(j)] = fi >= 0 ? ws.local[static_cast<std::size_t>(fi)] : -1;
  }

  // The bilateral block's pattern and values (upper triangle by columns = ODE's lower by rows).
  ws.colptr.resize(static_cast<std::size_t>(nb) + 1);
  ws.rowind.clear();
  ws.values.clear();
  for (int r = 0; r < nb; ++r) {
    const double* row = A + static_cast<std::size_t>(ws.bidx[static_cast<std::size_t>(r)]) * nskip;
    ws.colptr[static_cast<std::size_t>(r)] = static_cast<int>(ws.rowind.size());
    for (int c = 0; c < r; ++c) {
      const double v = row[ws.bidx[static_cast<std::size_t>(c)]];
      if (v != 0) {
        ws.rowind.push_back(c);
        ws.values.push_back(v);
      }
    }
    ws.rowind.push_back(r);
    ws.values.push_back(row[ws.bidx[static_cast<std::size_t>(r)]]);
  }
  ws.colptr[static_cast<std::size_t>(nb)] = static_cast<int>(ws.rowind.size());
  BilateralSolver& solver = solver_for_pattern(ws, f, nb);
  if (!solver.factorize(ws.values.data())) return Outcome::Factorization;

  // Z = A_BB^-1 [A_BN | b_B].
  const std::size_t nbz = static_cast<std::size_t>(nb);
  ws.abn.resize(nbz * static_cast<std::size_t>(nn));
  ws.z.resize(nbz * static_cast<std::size_t>(nn + 1));
  for (int j = 0; j < nn; ++j) {
    const int gi = ws.nidx[static_cast<std::size_t>(j)];
    const double* rowi = A + static_cast<std::size_t>(gi) * nskip;
    double* col = ws.abn.data() + static_cast<std::size_t>(j) * nbz;
    for (int r = 0; r < nb; ++r) {
      const int gb = ws.bidx[static_cast<std::size_t>(r)];
      col[r] = gb < gi ? rowi[gb] : A[static_cast<std::size_t>(gb) * nskip + static_cast<std::size_t>(gi)];
    }
  }
  std::copy(ws.abn.begin(), ws.abn.end(), ws.z.begin());
  for (int r = 0; r < nb; ++r)
    ws.z[static_cast<std::size_t>(nn) * nbz + static_cast<std::size_t>(r)] = pairsbx[2 * ws.bidx[static_cast<std::size_t>(r)]];
  solver.solve(ws.z.data(), nn + 1);

  // The Schur complement S = A_NN - A_NB Z_N and its right-hand side b_N - A_NB z_b, solved by ODE.
  const Eigen::Map<const Eigen::MatrixXd> abn(ws.abn.data(), nb, nn), z(ws.z.data(), nb, nn + 1);
  ws.g.noalias() = abn.transpose() * z;
  const int nskr = dPAD(nn);
  ws.s.resize(static_cast<std::size_t>(nn) * static_cast<std::size_t>(std::max(nskr, 1)));
  ws.pbx.resize(2 * static_cast<std::size_t>(nn));
  ws.plh.resize(2 * static_cast<std::size_t>(nn));
  ws.wr.resize(static_cast<std::size_t>(nn));
  for (int j = 0; j < nn; ++j) {
    const int gj = ws.nidx[static_cast<std::size_t>(j)];
    const double* rowj = A + static_cast<std::size_t>(gj) * nskip;
    double* srow = ws.s.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(nskr);
    for (int k = 0; k <= j; ++k) srow[k] = rowj[ws.nidx[static_cast<std::size_t>(k)]] - ws.g(j, k);
    ws.pbx[2 * static_cast<std::size_t>(j)] = pairsbx[2 * gj] - ws.g(j, nn);
    ws.pbx[2 * static_cast<std::size_t>(j) + 1] = 0;
    ws.plh[2 * static_cast<std::size_t>(j)] = pairslh[2 * gj];
    ws.plh[2 * static_cast<std::size_t>(j) + 1] = pairslh[2 * gj + 1];
  }
  if (nn > 0)
    dantzig(arena, static_cast<unsigned>(nn), ws.s.data(), ws.pbx.data(), outer_w ? ws.wr.data() : nullptr, 0,
            ws.plh.data(), findex ? ws.fr.data() : nullptr);

  // Back-substitution: x_B = z_b - Z_N x_N.
  for (int j = 0; j < nn; ++j) {
    const int gj = ws.nidx[static_cast<std::size_t>(j)];
    pairsbx[2 * gj + 1] = ws.pbx[2 * static_cast<std::size_t>(j) + 1];
    if (outer_w) outer_w[gj] = ws.wr[static_cast<std::size_t>(j)];
  }
  for (int r = 0; r < nb; ++r) {
    double xb = z(r, nn);
    for (int j = 0; j < nn; ++j) xb -= z(r, j) * ws.pbx[2 * static_cast<std::size_t>(j) + 1];
    const int gb = ws.bidx[static_cast<std::size_t>(r)];
    pairsbx[2 * gb + 1] = xb;
    if (outer_w) outer_w[gb] = 0;
  }
  return Outcome::Fast;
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

// A temporary arena for offline solves. ODE 0.16.2's arena starts with its allocation cursor, its
// first and its end address; a fresh arena's cursor is null until reset (which is inline in ODE).
struct ArenaLayout {
  void* current;
  void* begin;
  void* end;
};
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

LcpFactorization default_lcp_factorization() { return LcpFactorization::Dense; }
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
  if (!fast) ode(arena, static_cast<unsigned>(p.n), q.A.data(), q.pbx.data(), nullptr, static_cast<unsigned>(p.nub), q.plh.data(), fi);
  x = q.x();
  return fast;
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
      ode(arena, n, A, pairsbx, w, nub, pairslh, findex);
    }
  } else {
    ode(arena, n, A, pairsbx, w, nub, pairslh, findex);
  }
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  k.seconds += s;
  if (exact) k.exact_seconds += s;
}
