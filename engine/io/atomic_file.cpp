#include "engine/io/atomic_file.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>

#include <fcntl.h>
#include <unistd.h>

namespace nw::engine::io {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what, int err) {
  throw AtomicWriteError(path + ": " + what + (err != 0 ? std::string(": ") + std::strerror(err) : std::string()));
}

void fsync_folder_of(const std::string& path) {
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;  // best effort: some file systems do not allow it
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

AtomicFile::AtomicFile(std::string path, AtomicWriteOptions opt)
    : path_(std::move(path)), tmp_(path_ + ".tmp"), opt_(opt) {
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (f_ == nullptr) fail(path_, "cannot write (creating " + tmp_ + ")", errno);
}

AtomicFile::~AtomicFile() { abandon(); }

void AtomicFile::write(std::string_view text) {
  if (f_ == nullptr) fail(path_, "write after commit", 0);
  if (!text.empty() && std::fwrite(text.data(), 1, text.size(), f_) != text.size()) {
    const int err = errno;
    abandon();
    fail(path_, "cannot write " + tmp_, err);
  }
}

void AtomicFile::abandon() {
  if (f_ == nullptr) return;
  std::fclose(f_);
  f_ = nullptr;
  std::remove(tmp_.c_str());
}

void AtomicFile::commit() {
  if (f_ == nullptr) fail(path_, "commit of a file already committed or abandoned", 0);
  bool ok = std::fflush(f_) == 0;
  int err = ok ? 0 : errno;
  if (ok && opt_.durable && ::fsync(::fileno(f_)) != 0) ok = false, err = errno;
  const bool closed = std::fclose(f_) == 0;
  f_ = nullptr;
  if (ok && !closed) ok = false, err = errno;
  if (!ok) {
    std::remove(tmp_.c_str());
    fail(path_, "cannot write " + tmp_, err);
  }
  std::error_code ec;
  if (opt_.keep_prev && std::filesystem::exists(path_, ec)) {
    if (::rename(path_.c_str(), (path_ + ".prev").c_str()) != 0) {
      err = errno;
      std::remove(tmp_.c_str());
      fail(path_, "cannot rename to " + path_ + ".prev", err);
    }
  }
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) {
    err = errno;
    std::remove(tmp_.c_str());
    fail(path_, "cannot rename " + tmp_ + " into place", err);
  }
  if (opt_.durable) fsync_folder_of(path_);
}

void write_file_atomic(const std::string& path, std::string_view text, AtomicWriteOptions opt) {
  AtomicFile f(path, opt);
  f.write(text);
  f.commit();
}

}  // namespace nw::engine::io
