#include "engine/gnuplot.hpp"

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace nw::engine {
namespace {
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}
}  // namespace

std::string gnuplot_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

void run_gnuplot(const std::string& script, const std::string& expected_png) {
  namespace fs = std::filesystem;
  const std::string log = script + ".log";
  std::error_code ec;
  fs::remove(expected_png, ec);
  const int status = std::system(("gnuplot " + shell_quote(script) + " > " + shell_quote(log) + " 2>&1").c_str());
  auto log_text = [&] {
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  if (status == -1) throw std::runtime_error("cannot start a shell to run gnuplot");
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  if (code == 127) throw std::runtime_error("gnuplot not found (install gnuplot-nox): " + log_text());
  if (code != 0) throw std::runtime_error("gnuplot failed (status " + std::to_string(code) + ") on " + script + ": " + log_text());
  if (!fs::exists(expected_png) || fs::file_size(expected_png) == 0) throw std::runtime_error("gnuplot wrote no " + expected_png + ": " + log_text());
}

}  // namespace nw::engine
