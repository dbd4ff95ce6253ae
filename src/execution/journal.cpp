#include "metrobot/execution/journal.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::exec {
namespace {

const std::string kSumKey = ",\"sum\":\"";

std::string now_utc() {
  using namespace std::chrono;
  const auto now = system_clock::now();
  const std::time_t t = system_clock::to_time_t(now);
  const long ms = long(duration_cast<milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return fmt::format("{}.{:03d}Z", buf, ms);
}

std::string body_of(const JournalEvent& e) {
  json j = {{"seq", e.seq}, {"time", e.time}, {"type", e.type}, {"waypoint", e.waypoint}, {"payload", e.payload}};
  return j.dump();  // keys sorted (std::map): canonical
}

/// Verifies one line (without its newline); fills `e`. Returns an error text or "".
std::string decode(const std::string& line, JournalEvent& e) {
  const size_t pos = line.rfind(kSumKey);
  if (pos == std::string::npos) return "no checksum";
  const std::string sum = line.substr(pos + kSumKey.size());
  if (sum.size() != 64 + 2 || sum.substr(64) != "\"}") return "malformed checksum";
  const std::string body = line.substr(0, pos) + "}";
  if (sha256_hex(body) != sum.substr(0, 64)) return "checksum mismatch";
  try {
    json j = json::parse(body);
    e.seq = j.at("seq").get<long>();
    e.time = j.at("time").get<std::string>();
    e.type = j.at("type").get<std::string>();
    e.waypoint = j.at("waypoint").get<int>();
    e.payload = j.at("payload");
  } catch (const std::exception& ex) {
    return std::string("bad event: ") + ex.what();
  }
  return "";
}

struct Parsed {
  std::vector<JournalEvent> events;
  size_t good_bytes = 0;  ///< length of the verified prefix
};

Parsed parse(const std::string& text, const std::string& path) {
  Parsed p;
  size_t start = 0;
  int line_no = 0;
  while (start < text.size()) {
    ++line_no;
    const size_t nl = text.find('\n', start);
    if (nl == std::string::npos) break;  // torn last line (no newline): dropped
    const std::string line = text.substr(start, nl - start);
    JournalEvent e;
    std::string err = decode(line, e);
    if (err.empty() && e.seq != long(p.events.size()) + 1)
      err = fmt::format("sequence number {} where {} was expected", e.seq, p.events.size() + 1);
    if (!err.empty()) {
      if (nl + 1 >= text.size()) break;  // bad last line: a crash mid-append, dropped
      throw InputError(path, line_no, "journal",
                       "corrupt journal event (" + err + "); it is not the last line, so it is not a torn append");
    }
    p.events.push_back(std::move(e));
    start = nl + 1;
    p.good_bytes = start;
  }
  return p;
}

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void fsync_dir(const std::string& dir) {
  int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

std::string Journal::encode(const JournalEvent& e) {
  std::string body = body_of(e);
  const std::string sum = sha256_hex(body);
  body.pop_back();  // the closing brace
  return body + kSumKey + sum + "\"}\n";
}

std::vector<JournalEvent> Journal::read(const std::string& dir) {
  const std::string path = (fs::path(dir) / "journal.jsonl").string();
  return parse(read_all(path), path).events;
}

Journal::Journal(const std::string& dir, const std::string& field) : path_((fs::path(dir) / "journal.jsonl").string()) {
  fs::create_directories(dir);
  const bool existed = fs::exists(path_);
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(fmt::format("cannot open {}: {}", path_, std::strerror(errno)));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    fd_ = -1;
    throw InputError(dir, 0, field, "is in use by another metrobot process (one process per campaign)");
  }
  if (!existed) fsync_dir(dir);
  const std::string text = read_all(path_);
  Parsed p;
  try {
    p = parse(text, path_);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  events_ = std::move(p.events);
  if (p.good_bytes < text.size()) {
    recovered_ = long(text.size() - p.good_bytes);
    if (::ftruncate(fd_, off_t(p.good_bytes)) != 0 || ::fsync(fd_) != 0)
      throw std::runtime_error(fmt::format("cannot truncate the torn end of {}", path_));
  }
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

const JournalEvent& Journal::append(const std::string& type, int waypoint, json payload) {
  JournalEvent e;
  e.seq = long(events_.size()) + 1;
  e.time = now_utc();
  e.type = type;
  e.waypoint = waypoint;
  e.payload = std::move(payload);
  const std::string line = encode(e);
  write_all(fd_, line, path_);  // one write() of the whole line on an O_APPEND file
  if (::fsync(fd_) != 0) throw std::runtime_error(fmt::format("fsync {} failed: {}", path_, std::strerror(errno)));
  events_.push_back(std::move(e));
  return events_.back();
}

bool CampaignState::done(int w) const {
  for (const auto& m : measured)
    if (m.waypoint == w) return true;
  for (const auto& s : skipped)
    if (s.first == w) return true;
  return false;
}

nlohmann::ordered_json CampaignState::to_json() const {
  using ojson = nlohmann::ordered_json;
  ojson j = ojson::object();
  j["total"] = total;
  j["measured"] = ojson::array();
  j["skipped"] = ojson::array();
  j["failed"] = ojson::array();
  j["pending"] = pending;
  for (const auto& m : measured) {
    ojson files = ojson::array();
    for (const auto& [p, h] : m.files) files.push_back({{"path", p}, {"sha256", h}});
    j["measured"].push_back({{"waypoint", m.waypoint}, {"files", files}});
  }
  for (const auto& [w, r] : skipped) j["skipped"].push_back({{"waypoint", w}, {"reason", r}});
  for (const auto& [w, r] : failed) j["failed"].push_back({{"waypoint", w}, {"reason", r}});
  return j;
}

CampaignState replay(const std::vector<JournalEvent>& events, const std::vector<int>& ids) {
  CampaignState s;
  s.total = int(ids.size());
  std::map<int, CampaignState::Measured> measured;
  std::map<int, std::string> skipped, failed;
  for (const auto& e : events) {
    if (e.type == "measured") {
      CampaignState::Measured m{e.waypoint, {}};
      for (const auto& f : e.payload.value("files", json::array()))
        m.files.emplace_back(f.at("path").get<std::string>(), f.at("sha256").get<std::string>());
      measured.emplace(e.waypoint, std::move(m));  // the first one counts (there is only one)
      failed.erase(e.waypoint);
    } else if (e.type == "skipped") {
      skipped.emplace(e.waypoint, e.payload.value("reason", std::string()));
      failed.erase(e.waypoint);
    } else if (e.type == "failed") {
      if (!measured.count(e.waypoint) && !skipped.count(e.waypoint))
        failed[e.waypoint] = e.payload.value("reason", std::string());
    } else if (e.type == "started" || e.type == "resumed") {
      ++s.runs;
      s.finished = s.paused = false;
    } else if (e.type == "finished") {
      s.finished = true;
    } else if (e.type == "paused") {
      s.paused = true;
    }
  }
  for (int id : ids) {
    if (auto it = measured.find(id); it != measured.end())
      s.measured.push_back(it->second);
    else if (auto sk = skipped.find(id); sk != skipped.end())
      s.skipped.emplace_back(id, sk->second);
    else if (auto f = failed.find(id); f != failed.end())
      s.failed.emplace_back(id, f->second);
    else
      s.pending.push_back(id);
  }
  return s;
}

}  // namespace metrobot::exec
