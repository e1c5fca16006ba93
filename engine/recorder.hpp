// Trajectory recorder: a CSV row (RFC 4180, one header row, SI units in the column names) at a chosen
// rate. Columns: time, base pose and yaw, all joint angles, COM, COP, foot contact flags, forces and
// positions, commands, the leg-collision flag, and the 3D points of a stick figure (for `plot`).
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "engine/io/atomic_file.hpp"
#include "model/controller.hpp"
#include "model/robot.hpp"

namespace nw::engine {

class Recorder {
 public:
  Recorder(std::string path, double rate_hz);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Writes the header (to a temporary file); with a controller, its probes become columns c_<name>.
  void begin(const model::RobotModel& m, const model::Controller* controller = nullptr);
  // Writes a row when a sample is due; `fell` flags the samples from the fall onwards.
  void sample(const model::Robot& r, const model::Command& c, bool fell = false,
              const model::Controller* controller = nullptr);
  void end();                                              // flushes and renames into place
  long rows() const { return rows_; }

  // Names of the stick-figure points, in column order (p_<name>_x_m, ..._y_m, ..._z_m).
  static const std::vector<std::string>& stick_points();

 private:
  std::string path_;
  double period_;
  double next_t_ = 0;
  std::unique_ptr<io::AtomicFile> file_;  // while recording: the temporary file, put in place by end()
  std::FILE* f_ = nullptr;                // file_'s stream
  long rows_ = 0;
  std::size_t probes_ = 0;
  std::vector<double> probe_values_;
};

}  // namespace nw::engine
