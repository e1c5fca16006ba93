// The one way neurowalk replaces a file: write a sibling `PATH.tmp`, then rename it over PATH, so a
// reader (or a crash, a full disk, a kill) sees the old file or the new one, never half of one.
//
//   write_file_atomic(path, text)                    a whole text at once
//   AtomicFile f(path); fprintf(f.stream(), ...); f.commit();   streamed (trajectories)
//
// Options: keep_prev renames the file being replaced to PATH.prev first (the previous tables and
// checkpoints stay readable); durable flushes the data and the folder to the disk before returning
// (checkpoints). A failure throws AtomicWriteError naming the file and the reason, removes the
// temporary file and leaves PATH as it was (with keep_prev: PATH or PATH.prev holds the old data).
// Writers of one PATH must be serialised by the caller (campaign folders hold a lock).
#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>
#include <string_view>

namespace nw::engine::io {

class AtomicWriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct AtomicWriteOptions {
  bool keep_prev = false;  // rename the replaced file to PATH.prev
  bool durable = false;    // fsync the file and its folder
};

void write_file_atomic(const std::string& path, std::string_view text, AtomicWriteOptions opt = {});

// A file written as a stream and put in place by commit(); destroyed uncommitted, it leaves PATH as
// it was and removes its temporary file.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path, AtomicWriteOptions opt = {});
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::FILE* stream() { return f_; }
  const std::string& path() const { return path_; }
  const std::string& temporary_path() const { return tmp_; }
  void write(std::string_view text);
  void commit();  // throws AtomicWriteError; the file is then PATH
  void abandon();  // removes the temporary file; PATH unchanged

 private:
  std::string path_, tmp_;
  AtomicWriteOptions opt_;
  std::FILE* f_ = nullptr;
};

}  // namespace nw::engine::io
