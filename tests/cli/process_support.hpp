// Running the real binary from the command-line suites: start it as a child process with its output
// in a log file, wait for it, and kill it with SIGKILL at a chosen moment (the kill-and-resume tests).
#pragma once

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace nw::test {

// Starts NW_BINARY with `args`; stdout and stderr are appended to `log`.
inline pid_t spawn(const std::vector<std::string>& args, const std::filesystem::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    std::vector<char*> argv;
    std::string bin = NW_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(bin.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

// The exit code, or 128 + the signal that ended it.
inline int wait_exit(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

inline int run(const std::vector<std::string>& args, const std::filesystem::path& log) { return wait_exit(spawn(args, log)); }

inline std::size_t line_count(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

// Kills `pid` with SIGKILL as soon as `ready()` holds (polled every 0.3 ms; at the latest after
// 30 s). Returns true if it was killed, false if it had finished first.
inline bool kill_when(pid_t pid, const std::function<bool(double elapsed_s)>& ready) {
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (ready(el) || el > 30) break;
    std::this_thread::sleep_for(std::chrono::microseconds(300));
  }
  ::kill(pid, SIGKILL);
  wait_exit(pid);
  return true;
}

}  // namespace nw::test
