#include "engine/campaign/checkpoint.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>


#include <fmt/format.h>

#include "engine/campaign/config.hpp"
#include "engine/io/atomic_file.hpp"

namespace nw::engine::campaign {
namespace fs = std::filesystem;


void write_checked_file(const std::string& path, const std::string& body, bool keep_prev) {
  const std::string header = fmt::format("neurowalk-checkpoint {} fnv1a64={} bytes={}\n", kCheckpointFormatVersion,
                                         hex64(fnv1a64(body)), body.size());
  try {
    io::write_file_atomic(path, header + body, {.keep_prev = keep_prev, .durable = true});
  } catch (const io::AtomicWriteError& e) {
    throw CampaignError(e.what());
  }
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
  try {
    io::write_file_atomic(path, text);
  } catch (const io::AtomicWriteError& e) {
    throw CampaignError(e.what());
  }
}

}  // namespace nw::engine::campaign
