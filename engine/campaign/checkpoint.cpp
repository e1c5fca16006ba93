#include "engine/campaign/checkpoint.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include "engine/campaign/config.hpp"

namespace nw::engine::campaign {
namespace fs = std::filesystem;

namespace {

[[noreturn]] void io_fail(const std::string& path, const std::string& what) {
  throw CampaignError(fmt::format("{}: {}: {}", path, what, std::strerror(errno)));
}

void write_all(int fd, const std::string& data, const std::string& path) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      io_fail(path, "cannot write");
    }
    done += static_cast<std::size_t>(n);
  }
}

void fsync_dir(const std::string& path) {
  const std::string dir = fs::path(path).parent_path().empty() ? "." : fs::path(path).parent_path().string();
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;  // best effort: some file systems do not allow it
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

void write_checked_file(const std::string& path, const std::string& body, bool keep_prev) {
  const std::string header = fmt::format("neurowalk-checkpoint {} fnv1a64={} bytes={}\n", kCheckpointFormatVersion,
                                         hex64(fnv1a64(body)), body.size());
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) io_fail(tmp, "cannot create");
  try {
    write_all(fd, header, tmp);
    write_all(fd, body, tmp);
    if (::fsync(fd) != 0) io_fail(tmp, "cannot flush");
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  if (::close(fd) != 0) io_fail(tmp, "cannot close");
  std::error_code ec;
  if (keep_prev && fs::exists(path, ec)) {
    if (::rename(path.c_str(), (path + ".prev").c_str()) != 0) io_fail(path, "cannot rename to .prev");
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) io_fail(tmp, "cannot rename into place");
  fsync_dir(path);
}

std::string read_checked_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CampaignError(path + ": missing or unreadable");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const auto nl = text.find('\n');
  if (nl == std::string::npos) throw CampaignError(path + ": truncated (no header line)");
  const std::string header = text.substr(0, nl);
  int version = 0;
  char hash[17] = {0};
  unsigned long long bytes = 0;
  if (std::sscanf(header.c_str(), "neurowalk-checkpoint %d fnv1a64=%16[0-9a-f] bytes=%llu", &version, hash, &bytes) != 3)
    throw CampaignError(path + ": not a neurowalk checkpoint (bad header line)");
  if (version != kCheckpointFormatVersion)
    throw CampaignError(fmt::format("{}: checkpoint format version {} (this program reads version {})", path, version,
                                    kCheckpointFormatVersion));
  const std::string body = text.substr(nl + 1);
  if (body.size() != bytes)
    throw CampaignError(fmt::format("{}: truncated or extended: {} bytes of body, the header says {}", path,
                                    body.size(), bytes));
  if (hex64(fnv1a64(body)) != hash) throw CampaignError(path + ": checksum mismatch (the file is corrupted)");
  return body;
}

std::optional<LoadedJson> load_checked_json(const std::string& path, std::vector<std::string>* messages) {
  LoadedJson out;
  std::error_code ec;
  for (const std::string& p : {path, path + ".prev"}) {
    if (!fs::exists(p, ec)) continue;
    try {
      out.body = nlohmann::json::parse(read_checked_file(p));
      out.path = p;
      out.current_good = p == path;
      if (messages) messages->insert(messages->end(), out.messages.begin(), out.messages.end());
      return out;
    } catch (const CampaignError& e) {
      out.messages.push_back(e.what());
    } catch (const nlohmann::json::exception& e) {
      out.messages.push_back(p + ": checksum good but the JSON does not parse: " + e.what());
    }
  }
  if (messages) messages->insert(messages->end(), out.messages.begin(), out.messages.end());
  return std::nullopt;
}

void write_text_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) throw CampaignError(path + ": cannot write");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw CampaignError(path + ": cannot write: " + ec.message());
}

}  // namespace nw::engine::campaign
