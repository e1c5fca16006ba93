// Checked files: atomic, checksummed, versioned writes with the previous version kept as `.prev`.
//
// File format (text):
//   line 1: "neurowalk-checkpoint 1 fnv1a64=<16 hex digits> bytes=<n>"
//   then exactly n bytes of body (a JSON document), whose FNV-1a 64 hash is the one on line 1.
// Write: body -> PATH.tmp, fsync, rename PATH -> PATH.prev (if PATH is a good file), rename
// PATH.tmp -> PATH, fsync the directory. A crash at any moment leaves PATH or PATH.prev good.
// Read: the header, the length (truncation) and the checksum (corruption) are checked; on a bad
// or missing PATH, PATH.prev is tried, with a message.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace nw::engine::campaign {

inline constexpr int kCheckpointFormatVersion = 1;

// Writes `body` atomically as a checked file. keep_prev: move a current PATH to PATH.prev first
// (pass false when PATH is known to be bad, so that a good .prev is not overwritten).
// Throws CampaignError on an I/O error.
void write_checked_file(const std::string& path, const std::string& body, bool keep_prev = true);

// A plain atomic text write (temporary file, flush, rename), for exported tables. Throws CampaignError.
void write_text_atomic(const std::string& path, const std::string& text);

// Reads and verifies a checked file; returns the body. Throws CampaignError (missing, truncated,
// checksum mismatch, unknown version), naming the file.
std::string read_checked_file(const std::string& path);

struct LoadedJson {
  nlohmann::json body;
  std::string path;                   // the file that was used (PATH or PATH.prev)
  bool current_good = false;          // PATH itself was good
  std::vector<std::string> messages;  // why PATH was not used, if it was not
};

// PATH, else PATH.prev; nullopt if neither exists or both are bad (messages say why, if a
// file existed).
std::optional<LoadedJson> load_checked_json(const std::string& path, std::vector<std::string>* messages);

}  // namespace nw::engine::campaign
