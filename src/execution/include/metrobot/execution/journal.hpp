#pragma once
// Durable campaign journal: DIR/journal.jsonl, append-only, one event per line:
//
//   {"payload":{...},"seq":7,"time":"2026-12-14T04:07:04.123Z","type":"measured","waypoint":3,"sum":"<sha256>"}
//
// "sum" is the SHA-256 (hex) of the line's text before `,"sum":...` with the
// closing brace appended, i.e. of the event serialised without it. Every
// append is one write() of the whole line followed by fsync() before append()
// returns, so an event that append() returned is on disk.
//
// Recovery on open: a last line without its newline, or whose checksum or
// JSON does not verify (a crash mid-append), is truncated away (ftruncate +
// fsync) and reported in recovered_bytes(); a bad line before the last one,
// or a sequence gap, is an InputError naming the file and line.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace metrobot::exec {

struct JournalEvent {
  long seq = 0;
  std::string time;   ///< UTC, ISO 8601 with milliseconds
  std::string type;   ///< started, resumed, planned, reached, measured, skipped, failed, paused, finished
  int waypoint = -1;  ///< -1 for campaign-level events
  nlohmann::json payload = nlohmann::json::object();
};

class Journal {
 public:
  /// Opens (creating if missing) DIR/journal.jsonl, takes an exclusive
  /// flock on it (InputError if another process holds it; the kernel releases
  /// it when a process dies) and replays it.
  /// `field` names DIR in the InputError of a journal locked by another process.
  explicit Journal(const std::string& dir, const std::string& field = "dir");
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  /// Appends one event durably (write + fsync) and returns it with its seq.
  const JournalEvent& append(const std::string& type, int waypoint, nlohmann::json payload = nlohmann::json::object());
  const std::vector<JournalEvent>& events() const { return events_; }
  const std::string& path() const { return path_; }
  /// Bytes of a torn last line removed on open (0 if the file was clean).
  long recovered_bytes() const { return recovered_; }

  /// Reads a journal without modifying it (a torn last line is ignored).
  static std::vector<JournalEvent> read(const std::string& dir);
  /// Serialises one event as its journal line (with checksum and newline).
  static std::string encode(const JournalEvent& e);

 private:
  std::string path_;
  int fd_ = -1;
  long recovered_ = 0;
  std::vector<JournalEvent> events_;
};

/// Campaign state rebuilt from the events: a waypoint is done when it has a
/// `measured` or `skipped` event; failed when its last outcome is `failed`
/// and it is not done; pending otherwise.
struct CampaignState {
  struct Measured {
    int waypoint;
    std::vector<std::pair<std::string, std::string>> files;  ///< path relative to the journal dir, sha256
  };
  int total = 0;
  std::vector<Measured> measured;                    ///< by waypoint id
  std::vector<std::pair<int, std::string>> skipped;  ///< waypoint, reason
  std::vector<std::pair<int, std::string>> failed;   ///< waypoint, last reason
  std::vector<int> pending;
  bool finished = false;  ///< last run event is `finished`
  bool paused = false;    ///< last run event is `paused`
  int runs = 0;           ///< started + resumed events
  bool done(int waypoint) const;
  /// {"total", "measured", "skipped", "failed", "pending"} in this order (status --json).
  nlohmann::ordered_json to_json() const;
};
/// A state as JSON (its to_json()), e.g. inside a command's summary.
inline void to_json(nlohmann::json& j, const CampaignState& s) { j = s.to_json(); }
/// `ids`: the campaign's waypoint ids in order.
CampaignState replay(const std::vector<JournalEvent>& events, const std::vector<int>& ids);

}  // namespace metrobot::exec
