// The `exact` solver's LCP: dWorldStep's own constraint problem, solved to the same answer as ODE's
// dense Dantzig solver at a fraction of its cost (docs/physics.md, "The exact solver's fast LCP").
//
// dWorldStep builds one mixed LCP per island, A x = b + w with lo <= x <= hi, and hands it to ODE's
// internal dxSolveLCP through libode's PLT. The executable defines that function (exact_lcp.cpp), so
// libode's call lands here. Under Solver::Exact (an ExactLcpScope on the stepping thread) the rows
// without bounds (the hinges' 5 rows each; and, tentatively, the drives' rows, whose wide bounds are
// checked afterwards) are eliminated with a sparse LDL^T whose symbolic analysis is cached per
// sparsity pattern, ODE's Dantzig solves the small bounded part (contacts, friction, stops) on the
// Schur complement, and the eliminated rows are back-substituted. Any other
// thread, and any problem the fast path does not take, runs ODE's original unchanged.
//
// All state is per thread (workspace, caches, counters, mode): results do not depend on threads.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace nw::model {

// How the bilateral block is factorized: CHOLMOD (SuiteSparse, simplicial LDL^T), Eigen's
// SimplicialLDLT, a dense Cholesky of the block (Eigen LLT), each solving A_BB^-1 [A_BN | b_B] for
// the Schur complement; or our own up-looking sparse LDL^T (AMD order) that factorizes A_BB and
// carries the elimination into the bounded rows (L_NB), so that S = A_NN - L_NB D L_NB^T comes from
// sparse rows without any multi-column solve. The default (Ldl) is the fastest measured
// (docs/physics.md, "The exact solver's fast LCP").
enum class LcpFactorization { Cholmod, EigenSimplicial, Dense, Ldl };
inline constexpr std::array<std::string_view, 4> kLcpFactorizationNames{"cholmod", "eigen", "dense", "ldl"};

// Per-thread counters of the interposed solver (since the thread started or the last reset).
struct LcpCounters {
  std::uint64_t calls = 0;        // dxSolveLCP calls that reached the interposer (every dWorldStep island)
  std::uint64_t exact_calls = 0;  // of which under Solver::Exact
  std::uint64_t fast = 0;         // solved by the fast path
  std::uint64_t fallbacks = 0;    // exact calls handed to ODE's Dantzig (the sum of the reasons below)
  std::uint64_t fallback_unavailable = 0;  // the ODE version check failed (see exact_lcp_available)
  std::uint64_t fallback_shape = 0;        // no bilateral rows, or a friction row indexes a bilateral row
  std::uint64_t fallback_factorization = 0;  // the bilateral block is not numerically positive definite
  std::uint64_t analyses = 0;     // symbolic analyses (sparsity patterns not in the cache)
  std::uint64_t respeculated = 0;  // fast calls solved twice: a drive's row left its bounds (see exact_lcp.cpp)
  // The friction pyramid (exact calls only; see solve_lcp_coulomb): calls whose first Dantzig answer
  // held a friction row outside |x_f| <= mu x_n, the re-solves they took, and those still outside
  // after kCoulombMaxSolves re-solves (their last answer is kept).
  std::uint64_t coulomb_corrected = 0;
  std::uint64_t coulomb_solves = 0;
  std::uint64_t coulomb_unconverged = 0;
  double seconds = 0;             // wall time in the LCP, all calls
  double exact_seconds = 0;       // of which under Solver::Exact
  LcpCounters& operator+=(const LcpCounters& o);
};
LcpCounters lcp_counters();  // this thread's
void reset_lcp_counters();   // this thread's

// Turns the fast path on (or off) on this thread for the scope's lifetime (World::step uses one).
class ExactLcpScope {
 public:
  explicit ExactLcpScope(bool on = true);
  ~ExactLcpScope();
  ExactLcpScope(const ExactLcpScope&) = delete;
  ExactLcpScope& operator=(const ExactLcpScope&) = delete;

 private:
  bool saved_;
};

// True if the fast path can run: libode is 0.16.2 in double precision (the internal function's
// signature and argument layout are that version's), and this executable's definition is the one
// resolved. Otherwise `why` says what failed; the exact solver then runs ODE's solver (counted in
// fallback_unavailable) after one warning on stderr.
bool exact_lcp_available(std::string* why = nullptr);

// The factorization the fast path uses on this thread (default: the shipped one).
void set_lcp_factorization(LcpFactorization f);
LcpFactorization lcp_factorization();
LcpFactorization default_lcp_factorization();

// One LCP as dWorldStep poses it, for tests and benchmarks.
struct LcpProblem {
  int n = 0;
  int nub = 0;               // ODE's count of leading unbounded rows (informative; the fast path finds its own)
  std::vector<double> A;     // n x n, row-major, symmetric (mirrored from the lower triangle ODE fills)
  std::vector<double> b, lo, hi;
  std::vector<int> findex;   // empty: none
};

// Hands each LCP reaching the interposer on this thread (under any solver) to `sink`, before it is
// solved; an empty function stops. For tests: the sink may solve the problem offline (below).
using LcpSink = std::function<void(const LcpProblem&)>;
void record_lcps(LcpSink sink);

// The friction pyramid. ODE's Dantzig bounds a friction row (findex >= 0) by +-mu x_normal with the
// normal it has when the row enters its pivoting, and does not revisit the bound when later rows
// change that normal; its answers can hold friction outside the pyramid, up to friction with no
// normal force at all, or a sliding contact with less friction than mu x_n (docs/physics.md,
// "Friction in the exact solver"). The exact solver solves as ODE does and then, while the answer
// is not a solution with Coulomb's pyramid (a friction row above |mu x_n|, mu = the row's hi, or one
// below it that slides), solves again with every friction row's bounds fixed at +-mu times its
// normal in the last answer, until an answer is one (to 0.1 % of 1 N + the cap).
// From the fifth re-solve on, the bounds move halfway towards the last answer's caps (an impact can
// make the plain iteration alternate); an answer still outside after kCoulombMaxSolves re-solves
// has its friction clipped to the caps (counted in coulomb_unconverged).
inline constexpr int kCoulombMaxSolves = 60;
// The largest excess |x_f| - |mu x_n| over the friction rows of x (0 when none; negative when all
// are inside).
double friction_excess(const LcpProblem& p, const std::vector<double>& x);

// Offline solves of a recorded problem: ODE's own Dantzig on the whole problem; the same followed by
// the pyramid's fixed point (what the exact solver computes when its fast path declines); and the
// fast path with factorization f (returns false, and the second answer in x, where it declines).
std::vector<double> solve_lcp_ode(const LcpProblem& p);
std::vector<double> solve_lcp_coulomb(const LcpProblem& p);
bool solve_lcp_exact(const LcpProblem& p, LcpFactorization f, std::vector<double>& x);

}  // namespace nw::model
