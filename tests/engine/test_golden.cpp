// Golden trajectory hashes: what a refactor must not move. Each case runs one episode (3 s, torque
// noise on) and compares its trajectory hash (FNV-1a over the waist position and every joint's angle
// after every step, engine/episode.hpp) with the value pinned below. A refactor of the controller,
// the plant or the physics that changes a single bit of any trajectory fails here; a commit that
// changes one on purpose re-pins it and says why in its message (docs/architecture.md, "Golden
// hashes").
//
// The hashes are bit-exact results of floating-point code, so they hold on machines whose maths
// library returns the same bits. glibc picks its exp/log/pow/sin/... implementation at run time
// from the CPU's features; a machine whose library answers differently (the fingerprint below)
// skips these cases with the reason instead of failing on a difference that is not ours.
//
// Re-pin: NW_GOLDEN_PRINT=1 build/test_engine --gtest_filter='Golden*' prints the table.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#if defined(NW_HAVE_LIBMVEC) && defined(__x86_64__) && defined(__SSE2__)
#include <emmintrin.h>
extern "C" __m128d _ZGVbN2v_exp(__m128d);  // glibc's libmvec, as the muscle batch calls it
#define NW_GOLDEN_MVEC 1
#endif

#include "engine/controller_file.hpp"
#include "engine/episode.hpp"
#include "engine/scenario_setup.hpp"

using namespace nw;

namespace {

std::uint64_t fnv(std::uint64_t h, double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  for (int i = 0; i < 8; ++i) {
    h ^= (bits >> (8 * i)) & 0xffu;
    h *= 0x100000001b3ull;
  }
  return h;
}

// The bits of the maths functions the simulation calls, on arguments spread over their ranges.
std::uint64_t libm_fingerprint() {
  std::uint64_t h = 0xcbf29ce484222325ull;
  std::uint64_t s = 0x9e3779b97f4a7c15ull;
  for (int i = 0; i < 20000; ++i) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    const double u = static_cast<double>(s >> 11) * 0x1.0p-53;  // [0, 1)
    const double x = 40.0 * u - 20.0;
    h = fnv(h, std::exp(x));
    h = fnv(h, std::log(u + 1e-3));
    h = fnv(h, std::pow(u + 0.5, x));
    h = fnv(h, std::sin(x));
    h = fnv(h, std::cos(x));
    h = fnv(h, std::tan(0.07 * x));
    h = fnv(h, std::atan2(x, u - 0.5));
    h = fnv(h, std::tanh(x));
    h = fnv(h, std::sqrt(u));
    h = fnv(h, std::acos(2.0 * u - 1.0));
    h = fnv(h, std::asin(2.0 * u - 1.0));
#ifdef NW_GOLDEN_MVEC
    double two[2];
    _mm_storeu_pd(two, _ZGVbN2v_exp(_mm_set_pd(-x, x)));
    h = fnv(fnv(h, two[0]), two[1]);
#endif
  }
  return h;
}

// Measured on the development machine (Debian 12, glibc 2.36 with libmvec, x86-64 with FMA and AVX2) when the
// hashes were pinned.
constexpr std::uint64_t kPinnedFingerprint = 0x0374d4dbb6e9b7dfull;

struct Case {
  const char* name;
  const char* controller;  // a type name or a file under the source tree
  const char* physics;     // "declared" (the file's [physics]), or a solver name
  std::uint64_t seed;
  double v_ref;
  std::uint64_t hash;  // pinned
};

// The default nms controller from stance (it does not walk: the hash pins the plant, the muscles,
// the reflexes and the contact), and the committed references from their declared starts.
// Re-pinned in session 20 for the two "exact" cases only: the exact solver's friction now keeps to
// the pyramid (docs/physics.md, "Friction in the exact solver"); every other hash is unchanged.
constexpr Case kCases[] = {
    {"nms_default_quickstep", "nms", "quickstep", 1, 0.65, 0xa0b6c5fb7be17fd8ull},
    {"nms_default_worldstep", "nms", "worldstep", 2, 0.65, 0x9517b31495dd8abeull},
    {"nms_default_exact", "nms", "exact", 3, 0.65, 0x6bd7849acce7a305ull},
    {"straight_declared_s1", "results/reference/straight.toml", "declared", 1, 0.9, 0xa5d86f909c524610ull},
    {"straight_declared_s2", "results/reference/straight.toml", "declared", 2, 0.7, 0x514511c9cb236b09ull},
    {"straight_exact", "results/reference/straight.toml", "exact", 1, 0.9, 0x6441fe302a4f1da6ull},
    {"straight_quickstep100", "results/reference/straight.toml", "quickstep", 4, 0.9, 0xd5b44ea33e4833abull},
    {"assisted_declared", "results/reference/straight_assisted.toml", "declared", 1, 0.65, 0x7aedef57f9b0a399ull},
};

bool print_mode() { return std::getenv("NW_GOLDEN_PRINT") != nullptr; }

std::uint64_t run_case(const Case& c) {
  const std::string src = c.controller[0] == 'r' ? std::string(NW_SOURCE_DIR) + "/" + c.controller : c.controller;
  const engine::ControllerConfig cfg = engine::load_controller_config(src);
  const auto spec = engine::make_controller(cfg);
  engine::EpisodeSetup setup;
  setup.duration_s = 3.0;
  setup.robot.torque_noise = true;
  if (cfg.physics.declared) setup.robot.world = cfg.physics.world;
  const std::string physics = c.physics;
  if (physics == "quickstep") {
    setup.robot.world.solver = model::Solver::QuickStep;
    setup.robot.world.quickstep_iterations = c.controller[0] == 'r' ? 100 : 10;
  } else if (physics == "worldstep") {
    setup.robot.world.solver = model::Solver::WorldStep;
  } else if (physics == "exact") {
    setup.robot.world.solver = model::Solver::Exact;
  }
  const double v = c.v_ref;
  setup.command = [v](double) { return model::Command{v, 0.0}; };
  engine::apply_declared_start(setup, cfg.start);
  const auto r = engine::run_episode(model::coman(), *spec, setup, c.seed);
  EXPECT_NE(r.status, engine::EpisodeStatus::Diverged) << c.name << ": " << r.message;
  return r.trajectory_hash;
}

}  // namespace

TEST(Golden, TrajectoryHashesArePinned) {
  const std::uint64_t fp = libm_fingerprint();
  if (print_mode()) {
    std::printf("fingerprint 0x%016llxull\n", static_cast<unsigned long long>(fp));
    for (const Case& c : kCases)
      std::printf("%-24s 0x%016llxull\n", c.name, static_cast<unsigned long long>(run_case(c)));
    GTEST_SKIP() << "NW_GOLDEN_PRINT: printed, not compared";
  }
  if (fp != kPinnedFingerprint)
    GTEST_SKIP() << "this machine's maths library returns other bits than the one the hashes were pinned on "
                 << "(fingerprint " << std::hex << fp << ", pinned " << kPinnedFingerprint << ")";
  std::vector<std::uint64_t> seen;
  for (const Case& c : kCases) {
    const std::uint64_t h = run_case(c);
    EXPECT_EQ(h, c.hash) << c.name << " moved";
    // the cases differ from each other (a hash that ignored the controller or the physics would not)
    for (std::uint64_t o : seen) EXPECT_NE(h, o) << c.name;
    seen.push_back(h);
  }
}
