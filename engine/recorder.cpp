#include "engine/recorder.hpp"

#include <cmath>
#include <stdexcept>

namespace nw::engine {
using namespace nw::model;

namespace {
struct StickPoint {
  const char* name;
  int body;
  double x, y, z;  // in the link frame
};
// Link-frame origins are joint centres; feet and hands get extra points.
const StickPoint kPoints[] = {
    {"waist", kWaistBody, 0, 0, 0},
    {"chest", kTorsoBody, 0, 0, 0.0},
    {"head", kTorsoBody, -0.03, 0, 0.24},
    {"r_hip", body_of_joint(RHipLat), 0, 0, 0},
    {"r_knee", body_of_joint(RKneeSag), 0, 0, 0},
    {"r_ankle", body_of_joint(RAnkSag), 0, 0, 0},
    {"r_heel", body_of_joint(RAnkSag), -0.06, 0, -0.10},
    {"r_toe", body_of_joint(RAnkSag), 0.13, 0, -0.10},
    {"l_hip", body_of_joint(LHipLat), 0, 0, 0},
    {"l_knee", body_of_joint(LKneeSag), 0, 0, 0},
    {"l_ankle", body_of_joint(LAnkSag), 0, 0, 0},
    {"l_heel", body_of_joint(LAnkSag), -0.06, 0, -0.10},
    {"l_toe", body_of_joint(LAnkSag), 0.13, 0, -0.10},
    {"r_shoulder", body_of_joint(RShLat), 0, 0, 0},
    {"r_elbow", body_of_joint(RElbj), 0, 0, 0},
    {"r_hand", body_of_joint(RElbj), -0.015, 0, -0.22},
    {"l_shoulder", body_of_joint(LShLat), 0, 0, 0},
    {"l_elbow", body_of_joint(LElbj), 0, 0, 0},
    {"l_hand", body_of_joint(LElbj), -0.015, 0, -0.22},
};
}  // namespace

const std::vector<std::string>& Recorder::stick_points() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& p : kPoints) v.emplace_back(p.name);
    return v;
  }();
  return names;
}

Recorder::Recorder(std::string path, double rate_hz) : path_(std::move(path)), period_(1.0 / rate_hz) {
  if (!(rate_hz > 0) || !std::isfinite(rate_hz)) throw std::invalid_argument("record rate must be > 0 Hz");
}

Recorder::~Recorder() = default;  // an unfinished recording leaves no file (AtomicFile)

void Recorder::begin(const RobotModel& m, const Controller* controller) {
  file_ = std::make_unique<io::AtomicFile>(path_);  // throws io::AtomicWriteError naming the file
  f_ = file_->stream();
  std::fputs("t_s,base_x_m,base_y_m,base_z_m,base_qw,base_qx,base_qy,base_qz,yaw_rad", f_);
  for (const auto& j : m.joints) std::fprintf(f_, ",q_%s_rad", j.name.c_str());
  std::fputs(",com_x_m,com_y_m,com_z_m,cop_x_m,cop_y_m,contact_r,contact_l,fr_x_N,fr_y_N,fr_z_N,fl_x_N,fl_y_N,fl_z_N"
             ",copr_x_m,copr_y_m,copl_x_m,copl_y_m,footr_x_m,footr_y_m,footr_z_m,footr_yaw_rad"
             ",footl_x_m,footl_y_m,footl_z_m,footl_yaw_rad,v_ref_mps,h_ref,leg_collision,fell",
             f_);
  for (const auto& p : kPoints) std::fprintf(f_, ",p_%s_x_m,p_%s_y_m,p_%s_z_m", p.name, p.name, p.name);
  probes_ = 0;
  if (controller) {
    const auto names = controller->probe_names();
    for (const auto& n : names) std::fprintf(f_, ",c_%s", n.c_str());
    probes_ = names.size();
  }
  std::fputc('\n', f_);
  next_t_ = 0;
  rows_ = 0;
}

void Recorder::sample(const Robot& r, const Command& c, bool fell, const Controller* controller) {
  if (!f_) return;
  const double t = r.time();
  if (t + 1e-9 < next_t_) return;
  next_t_ += period_;
  const World& w = r.world();
  const LinkPose waist = w.link_pose(kWaistBody);
  const Eigen::Quaterniond q(waist.R);
  std::fprintf(f_, "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f", t, waist.p.x(), waist.p.y(), waist.p.z(), q.w(),
               q.x(), q.y(), q.z(), std::atan2(waist.R(1, 0), waist.R(0, 0)));
  for (int j = 0; j < kNumJoints; ++j) std::fprintf(f_, ",%.6f", w.joint_angle(j));
  const Vec3 com = w.com();
  const FootContact& fr = w.foot_contact(0);
  const FootContact& fl = w.foot_contact(1);
  const double fz = std::max(0.0, fr.force.z()) + std::max(0.0, fl.force.z());
  Vec3 cop = com;
  if (fz > 1e-6) cop = (std::max(0.0, fr.force.z()) * fr.cop + std::max(0.0, fl.force.z()) * fl.cop) / fz;
  std::fprintf(f_, ",%.6f,%.6f,%.6f,%.6f,%.6f,%d,%d", com.x(), com.y(), com.z(), cop.x(), cop.y(), fr.in_contact ? 1 : 0,
               fl.in_contact ? 1 : 0);
  std::fprintf(f_, ",%.3f,%.3f,%.3f,%.3f,%.3f,%.3f", fr.force.x(), fr.force.y(), fr.force.z(), fl.force.x(),
               fl.force.y(), fl.force.z());
  std::fprintf(f_, ",%.6f,%.6f,%.6f,%.6f", fr.cop.x(), fr.cop.y(), fl.cop.x(), fl.cop.y());
  for (int b : {kRFootBody, kLFootBody}) {
    const LinkPose p = w.link_pose(b);
    std::fprintf(f_, ",%.6f,%.6f,%.6f,%.6f", p.p.x(), p.p.y(), p.p.z(), model::yaw_of(p.R));
  }
  std::fprintf(f_, ",%.6f,%.6f,%d,%d", c.v_ref, c.h_ref, w.leg_collision() ? 1 : 0, fell ? 1 : 0);
  for (const auto& sp : kPoints) {
    const LinkPose p = w.link_pose(sp.body);
    const Vec3 x = p.p + p.R * Vec3(sp.x, sp.y, sp.z);
    std::fprintf(f_, ",%.5f,%.5f,%.5f", x.x(), x.y(), x.z());
  }
  if (probes_ > 0) {
    probe_values_.clear();
    if (controller) controller->probe(probe_values_);
    for (std::size_t i = 0; i < probes_; ++i)
      std::fprintf(f_, ",%.6g", i < probe_values_.size() ? probe_values_[i] : std::nan(""));
  }
  std::fputc('\n', f_);
  ++rows_;
}

void Recorder::end() {
  if (!file_) return;
  f_ = nullptr;
  auto file = std::move(file_);
  file->commit();  // throws io::AtomicWriteError naming the trajectory file
}

}  // namespace nw::engine
