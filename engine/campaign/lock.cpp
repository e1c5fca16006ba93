#include "engine/campaign/lock.hpp"

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <ostream>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <fmt/format.h>

#include "engine/campaign/config.hpp"

namespace nw::engine::campaign {
namespace fs = std::filesystem;

namespace {

std::string host_name() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "?";
  return buf;
}

double now_unix() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Tries to lock fd exclusively without waiting: 0 on success, else errno (EAGAIN/EACCES when held).
int try_lock(int fd) {
#ifdef F_OFD_SETLK
  struct flock fl{};
  fl.l_type = F_WRLCK;
  fl.l_whence = SEEK_SET;
  fl.l_start = 0;
  fl.l_len = 0;
  if (::fcntl(fd, F_OFD_SETLK, &fl) == 0) return 0;
  if (errno == EAGAIN || errno == EACCES) return errno;
  // a file system without fcntl locks: flock (every process on it takes this branch alike)
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return 0;
  return errno;
#else
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return 0;
  return errno;
#endif
}

// Whether some open file description holds a lock on fd's file (fd may be read-only).
bool is_locked(int fd) {
#ifdef F_OFD_GETLK
  struct flock fl{};
  fl.l_type = F_WRLCK;
  fl.l_whence = SEEK_SET;
  fl.l_start = 0;
  fl.l_len = 0;
  if (::fcntl(fd, F_OFD_GETLK, &fl) == 0) return fl.l_type != F_UNLCK;
  if (::flock(fd, LOCK_SH | LOCK_NB) != 0) return errno == EWOULDBLOCK;
  ::flock(fd, LOCK_UN);
  return false;
#else
  if (::flock(fd, LOCK_SH | LOCK_NB) != 0) return errno == EWOULDBLOCK;
  ::flock(fd, LOCK_UN);
  return false;
#endif
}

std::string read_fd(int fd) {
  std::string text;
  char buf[4096];
  ::lseek(fd, 0, SEEK_SET);
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > 65536) break;
  }
  return text;
}

std::optional<LockHolder> parse_holder(const std::string& text) {
  if (text.find_first_not_of(" \n\t") == std::string::npos) return std::nullopt;
  try {
    const auto j = nlohmann::json::parse(text);
    LockHolder h;
    h.pid = j.value("pid", 0L);
    h.host = j.value("host", std::string("?"));
    h.started_unix = j.value("started_unix", 0.0);
    h.command = j.value("command", std::string());
    h.iterations_at_start = j.value("iterations_at_start", std::size_t{0});
    return h;
  } catch (const std::exception&) {
    LockHolder h;
    h.host = "?";
    h.command = "(unreadable lock record)";
    return h;
  }
}

std::string describe(const LockHolder& h) {
  return fmt::format("pid {} on host {}{}", h.pid, h.host, h.command.empty() ? "" : " (campaign " + h.command + ")");
}

}  // namespace

nlohmann::json LockHolder::to_json() const {
  return {{"pid", pid}, {"host", host}, {"started_unix", started_unix}, {"command", command},
          {"iterations_at_start", iterations_at_start}};
}

std::string CampaignLock::path(const std::string& dir) { return (fs::path(dir) / "campaign.lock").string(); }

LockState probe_campaign_lock(const std::string& dir) {
  LockState s;
  const int fd = ::open(CampaignLock::path(dir).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return s;
  s.held = is_locked(fd);
  s.holder = parse_holder(read_fd(fd));
  ::close(fd);
  return s;
}

CampaignLock::CampaignLock(const std::string& dir, const std::string& command, std::size_t iterations_at_start,
                           std::ostream* messages) {
  const std::string p = path(dir);
  fd_ = ::open(p.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw CampaignError(fmt::format("{}: cannot open the campaign's lock file: {}", p, std::strerror(errno)));
  const int err = try_lock(fd_);
  if (err != 0) {
    const auto holder = parse_holder(read_fd(fd_));
    ::close(fd_);
    fd_ = -1;
    if (err != EAGAIN && err != EACCES && err != EWOULDBLOCK)
      throw CampaignError(fmt::format("{}: cannot lock: {}", p, std::strerror(err)));
    std::string who = holder ? describe(*holder) : "a process that has not written its pid yet";
    std::string hint = fmt::format("wait for it to end, or stop it (kill -TERM {}; a run or resume checkpoints and exits)",
                                   holder && holder->pid > 0 ? std::to_string(holder->pid) : std::string("<pid>"));
    if (holder && holder->host == host_name() && holder->pid > 0 && ::kill(static_cast<pid_t>(holder->pid), 0) != 0 &&
        errno == ESRCH)
      hint = fmt::format("pid {} is not running on this host, yet the lock is held: another process (perhaps a "
                         "child that inherited it) keeps it",
                         holder->pid);
    throw CampaignError(fmt::format(
        "{}: the campaign folder is in use: its lock {} is held by {}; {}. If you are sure no process uses "
        "the folder (e.g. a network file system lost the lock), remove {} and try again",
        dir, p, who, hint, p));
  }
  // the lock is ours; a record still in the file is that of a holder that died without releasing it
  if (const auto old = parse_holder(read_fd(fd_)); old && messages)
    *messages << fmt::format("campaign: note: {}: taking over the lock left by {} (no longer running)\n", p,
                             describe(*old));
  path_ = p;
  me_.pid = static_cast<long>(::getpid());
  me_.host = host_name();
  me_.started_unix = now_unix();
  me_.command = command;
  me_.iterations_at_start = iterations_at_start;
  try {
    write_record();
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

void CampaignLock::write_record() {
  const std::string rec = me_.to_json().dump() + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, rec.data(), rec.size(), 0) != static_cast<ssize_t>(rec.size()))
    throw CampaignError(fmt::format("{}: cannot write the lock record: {}", path_, std::strerror(errno)));
  ::fsync(fd_);
}

void CampaignLock::set_iterations_at_start(std::size_t n) {
  me_.iterations_at_start = n;
  write_record();
}

CampaignLock::~CampaignLock() {
  if (fd_ < 0) return;
  if (::ftruncate(fd_, 0) == 0) ::fsync(fd_);
  ::close(fd_);  // releases the lock
}

}  // namespace nw::engine::campaign
