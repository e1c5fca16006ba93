#pragma once
// Speed-dependent parameters (paper Sec. 2.2: nine key parameters of the straight-walking
// controller as linear or quadratic functions of v_ref; Sec. 3.3 / Appendix 7.2: the seven turning
// parameters as per-speed constants or as polynomials in v* = v_ref - 0.65). docs/controller.md
// explains the choice of the nine.
#include <array>
#include <string_view>

#include "model/nms/turning.hpp"

namespace nw::model::nms {

/// p(v) = clamp(K + L dv + M dv^2, lo, hi), dv = v_ref - v_star.
struct SpeedLaw {
  double K = 0, L = 0, M = 0;
  double lo = 0, hi = 1e9;  ///< output bounds (physical floors of the authors' code and ceilings)
  double operator()(double dv) const;
};

/// The nine speed-dependent parameters of the straight-walking controller.
enum SpeedParam : int {
  kSpTau = 0,   ///< CPG time constant [s] (quadratic)
  kSpThetaRef,  ///< trunk pitch reference of the stance hip PD [rad] (linear; the authors' CPG law)
  kSpHFL,       ///< CPG -> HFL gain (linear)
  kSpHAM1,      ///< CPG -> HAM gain, own stance drive (quadratic)
  kSpHAM2,      ///< CPG -> HAM gain, late-swing drive (linear)
  kSpGLU,       ///< CPG -> GLU gain (linear)
  kSpHAB,       ///< CPG -> HAB burst gain (linear)
  kSpGSOL,      ///< SOL positive force feedback gain (quadratic; reflex)
  kSpGVAS,      ///< VAS positive force feedback gain (linear; reflex)
  kNumSpeedParams
};
inline constexpr std::array<std::string_view, kNumSpeedParams> kSpeedParamNames = {
    "tau", "theta_ref", "k_HFL", "k_HAM1", "k_HAM2", "k_GLU", "k_HAB", "G_SOL", "G_VAS"};
/// Whether a law has a quadratic term (the others have M fixed at 0).
inline constexpr std::array<bool, kNumSpeedParams> kSpeedParamQuadratic = {
    true, false, false, true, false, false, false, true, false};

struct SpeedLaws {
  double v_star = 0.65;  ///< centre of the speed range [m/s]
  std::array<SpeedLaw, kNumSpeedParams> law{};
  /// Defaults: the authors' 2016 walking laws (v* = 0.6; docs/controller.md, "Speed laws") re-centred on 0.65 m/s; k_GLU
  /// constant as in that code; k_HAB 1; G_SOL, G_VAS the StimWalkCtrl constants.
  static SpeedLaws defaults();
  /// The nine values at v_ref.
  std::array<double, kNumSpeedParams> eval(double v_ref) const;
};

/// How the turning parameters depend on speed.
enum class TurningMode : int {
  kConstants = 0,    ///< the seven per-speed constants of Sec. 3.3 (one optimization per speed)
  kPolynomials = 1,  ///< Appendix 7.2 polynomials in v* = v_ref - 0.65 (16 coefficients)
};

struct TurningLaws {
  TurningMode mode = TurningMode::kPolynomials;
  TurningParams constants;
  TurningPolynomials poly;
  /// Clamps of the evaluated parameters (all >= 0: negative gains make no sense).
  TurningParams eval(double v_ref) const;
};

}  // namespace nw::model::nms
