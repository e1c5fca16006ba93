// The campaign folder's lock: one process at a time may run, resume or export a campaign.
//
// DIR/campaign.lock is locked with an open-file-description lock (fcntl F_OFD_SETLK; flock where
// that is missing). The kernel drops such a lock when its holder exits, however it exits (kill -9
// included), so a lock left by a dead process is never in the way: the next run takes it over. The
// file also holds one JSON line naming the holder (pid, host, start time, command), written after
// the lock is taken, for the messages and for `campaign status`; it is emptied on release. The file
// itself is never removed (removing it would let two processes lock two different files).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace nw::engine::campaign {

// What campaign.lock says about its holder (or last holder).
struct LockHolder {
  long pid = 0;
  std::string host;
  double started_unix = 0;          // when the holder took the lock [s since the epoch]
  std::string command;              // run, resume, export
  std::size_t iterations_at_start = 0;  // job iterations checkpointed when it started (for rates)
  nlohmann::json to_json() const;
};

struct LockState {
  bool held = false;                  // a live process holds the lock now
  std::optional<LockHolder> holder;   // the file's record (of the holder, or of a dead last holder)
};

// Whether DIR's lock is held, and by whom. Reads only (creates nothing).
LockState probe_campaign_lock(const std::string& dir);

class CampaignLock {
 public:
  // Takes DIR's lock (creating DIR/campaign.lock; DIR must exist). Throws CampaignError naming the
  // folder, the holder's pid and host and what to do if another process holds it. A record left by
  // a holder that died is reported on `messages` (if not null) and replaced.
  CampaignLock(const std::string& dir, const std::string& command, std::size_t iterations_at_start,
               std::ostream* messages);
  ~CampaignLock();  // empties the record and releases the lock
  CampaignLock(const CampaignLock&) = delete;
  CampaignLock& operator=(const CampaignLock&) = delete;

  // Rewrites the record with the job iterations checkpointed when the holder started.
  void set_iterations_at_start(std::size_t n);

  static std::string path(const std::string& dir);

 private:
  void write_record();
  int fd_ = -1;
  std::string path_;
  LockHolder me_;
};

}  // namespace nw::engine::campaign
