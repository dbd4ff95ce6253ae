// Loopback measurement-service client, protocol v1 (docs/PROTOCOL.md).
//
// One TCP connection at a time, newline-delimited JSON. Every failure inside
// measure() (refused connection, timeout, closed socket, garbage, device
// "failed", missing file or hash mismatch) becomes a failed try; tries are
// repeated options.retries times with exponential backoff; the last try's
// outcome is returned. The connection is dropped after any failed try so a
// late or stray reply can never be taken for the answer to a later request.
// Sockets: service_socket.cpp; the launched device program: service_process.cpp.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/core/strings.hpp"
#include "metrobot/devices/service_device.hpp"
#include "service_process.hpp"
#include "service_socket.hpp"

namespace metrobot::dev {
namespace {

namespace fs = std::filesystem;
using namespace detail;

constexpr const char* kProtocol = "metrobot-measure";
constexpr int kVersion = 1;
constexpr const char* kClient = "metrobot 0.1.0";

std::string excerpt(const std::string& s, std::size_t n = 80) {
  std::string out = s.size() > n ? s.substr(0, n) + "..." : s;
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  return out;
}

bool is_hex64(const std::string& s) {
  if (s.size() != 64) return false;
  for (char c : s)
    if (!std::isxdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

struct TryOutcome {
  exec::MeasureStatus status = exec::MeasureStatus::Failed;
  std::string message;
  bool permanent = false;  // retrying cannot help (version mismatch, device program gone)
  exec::MeasurementReply reply;
};

class ServiceDevice final : public exec::MeasurementDevice {
 public:
  explicit ServiceDevice(const ServiceDeviceOptions& o) : opt_(o) {
    host_ = o.host == "localhost" ? "127.0.0.1" : o.host;
    port_ = o.port;
    if (!o.launch_command.empty()) {
      launched_ = std::make_unique<LaunchedDevice>(o.launch_command, o.connect_timeout_s);
      if (port_ != 0 && port_ != launched_->port())
        throw InputError(
            "", 0, "device.port",
            fmt::format("the launched device announced port {} but the options say {}", launched_->port(), port_),
            std::to_string(port_));
      port_ = launched_->port();
    }
    name_ = fmt::format("service {}:{}", host_ == "::1" ? "[::1]" : host_, port_);
    // Eager handshake so name() and settle_time_s() are the device's own; a
    // failure here is not fatal: measure() reconnects and reports it.
    std::string err;
    bool permanent = false;
    if (!connect(err, permanent)) spdlog::warn("measurement device {}: {}", name_, err);
  }

  ~ServiceDevice() override {
    if (sock_) {
      std::string err;
      if (send_all(sock_.get(), "{\"type\":\"bye\"}\n", deadline_in(0.5), err)) {
        // Give the device a moment to read it and close its end.
        std::string line;
        const auto deadline = deadline_in(0.5);
        while (read_line(sock_.get(), buffer_, line, deadline, err) == ReadStatus::Line) {
        }
      }
      sock_.reset();
    }
    launched_.reset();
  }

  std::string name() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return name_;
  }

  bool check_ready(std::string* why) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (sock_) return true;  // the eager handshake (or the last measurement) left a live connection
    std::string err;
    bool permanent = false;
    if (connect(err, permanent)) return true;
    if (why)
      *why = fmt::format("measurement device '{}' at {}:{} is not reachable: {}", name_,
                         host_ == "::1" ? "[::1]" : host_, port_, err);
    return false;
  }

  double settle_time_s() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return std::max(opt_.settle_time_s, device_settle_s_);
  }

  exec::MeasurementReply measure(const exec::MeasurementRequest& request) override {
    try {
      std::lock_guard<std::mutex> lock(mutex_);
      return measure_locked(request);
    } catch (const std::exception& e) {
      exec::MeasurementReply r;
      r.status = exec::MeasureStatus::Failed;
      r.message = std::string("internal error in the service client: ") + e.what();
      return r;
    } catch (...) {
      exec::MeasurementReply r;
      r.status = exec::MeasureStatus::Failed;
      r.message = "internal error in the service client";
      return r;
    }
  }

 private:
  exec::MeasurementReply measure_locked(const exec::MeasurementRequest& request) {
    exec::MeasurementReply fail;
    fail.status = exec::MeasureStatus::Failed;
    // Request checks that no retry can fix.
    std::string data_dir = request.data_dir;
    if (data_dir.empty()) {
      fail.message = "request has an empty data_dir";
      return fail;
    }
    std::error_code ec;
    fs::path dir = fs::absolute(data_dir, ec);
    if (!ec) fs::create_directories(dir, ec);
    if (ec) {
      fail.message = fmt::format("data_dir '{}' cannot be created: {}", data_dir, ec.message());
      return fail;
    }
    dir = dir.lexically_normal();
    for (Eigen::Index i = 0; i < request.q.size(); ++i)
      if (!std::isfinite(request.q[i])) {
        fail.message = fmt::format("request joint {} is not finite", i + 1);
        return fail;
      }
    if (!request.T_base_tool.matrix().allFinite()) {
      fail.message = "request pose is not finite";
      return fail;
    }

    const int tries = opt_.retries + 1;
    std::string history;
    TryOutcome last;
    for (int t = 1; t <= tries; ++t) {
      if (t > 1) {
        const double backoff = opt_.retry_backoff_s * std::pow(2.0, t - 2);
        std::this_thread::sleep_for(std::chrono::duration<double>(std::min(backoff, 30.0)));
      }
      last = try_once(request, dir, t);
      if (last.status == exec::MeasureStatus::Ok) {
        if (t > 1) last.reply.message = fmt::format("ok on try {}/{} after: {}", t, tries, history);
        return last.reply;
      }
      sock_.reset();  // never reuse a connection after a failed try
      history += fmt::format("{}try {}/{}: {}", history.empty() ? "" : "; ", t, tries, last.message);
      spdlog::warn("measurement device {}: waypoint {} attempt {}: try {}/{}: {}", name_, request.waypoint_id,
                   request.attempt, t, tries, last.message);
      if (last.permanent) break;
    }
    exec::MeasurementReply r;
    r.status = last.status;
    r.metadata = last.reply.metadata;
    r.message = history;
    return r;
  }

  bool connect(std::string& err, bool& permanent) {
    permanent = false;
    sock_.reset();
    buffer_.clear();
    if (launched_) {
      const std::string gone = launched_->exited();
      if (!gone.empty()) {
        err = "the device program " + gone;
        permanent = true;
        return false;
      }
    }
    const auto deadline = deadline_in(opt_.connect_timeout_s);
    bool timed_out = false;
    Fd s = connect_loopback(host_, port_, deadline, err, timed_out);
    if (!s) return false;
    nlohmann::json hello = {{"type", "hello"}, {"protocol", kProtocol}, {"version", kVersion}, {"client", kClient}};
    if (!send_all(s.get(), hello.dump() + "\n", deadline, err)) {
      err = "handshake: " + err;
      return false;
    }
    std::string line;
    const ReadStatus st = read_line(s.get(), buffer_, line, deadline, err);
    if (st != ReadStatus::Line) {
      err = "handshake: " + describe_read(st, err, opt_.connect_timeout_s, "the hello reply");
      return false;
    }
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      err = "handshake: garbage reply (not a JSON object): '" + excerpt(line) + "'";
      return false;
    }
    const std::string type = j.value("type", std::string());
    if (type == "error") {
      err = "handshake refused by the device: " + j.value("message", std::string("(no message)"));
      permanent = true;
      return false;
    }
    if (type != "hello") {
      err = "handshake: garbage reply: expected type 'hello', got '" + excerpt(j.dump()) + "'";
      return false;
    }
    const auto proto = j.find("protocol");
    const auto ver = j.find("version");
    if (proto == j.end() || !proto->is_string() || *proto != kProtocol) {
      err = fmt::format("handshake: the device speaks protocol {}, not '{}'",
                        proto == j.end() ? "(none)" : proto->dump(), kProtocol);
      permanent = true;
      return false;
    }
    if (ver == j.end() || !ver->is_number_integer() || ver->get<int>() != kVersion) {
      err =
          fmt::format("handshake: protocol version mismatch: the device speaks version {}, metrobot speaks version {}",
                      ver == j.end() ? "(none)" : ver->dump(), kVersion);
      permanent = true;
      return false;
    }
    if (auto d = j.find("device"); d != j.end() && d->is_string() && !d->get<std::string>().empty())
      name_ = d->get<std::string>();
    if (auto st_s = j.find("settle_time_s");
        st_s != j.end() && st_s->is_number() && std::isfinite(st_s->get<double>()) && st_s->get<double>() >= 0.0)
      device_settle_s_ = st_s->get<double>();
    sock_ = std::move(s);
    return true;
  }

  static std::string describe_read(ReadStatus st, const std::string& err, double timeout_s, const char* what) {
    switch (st) {
      case ReadStatus::Timeout:
        return fmt::format("no {} within {} s", what, timeout_s);
      case ReadStatus::Closed:
        return fmt::format("the device closed the connection before sending {}", what);
      case ReadStatus::TooLong:
        return fmt::format("garbage: {} is longer than 1 MiB", what);
      case ReadStatus::Error:
        return err;
      case ReadStatus::Line:
        break;
    }
    return "?";
  }

  TryOutcome garbage(const std::string& what) {
    TryOutcome o;
    o.message = "garbage reply from the device: " + what;
    return o;
  }

  TryOutcome try_once(const exec::MeasurementRequest& request, const fs::path& dir, int t) {
    TryOutcome o;
    if (!sock_) {
      std::string err;
      if (!connect(err, o.permanent)) {
        o.message = err;
        return o;
      }
    }
    const long long id = ++next_id_;
    nlohmann::json T = nlohmann::json::array();
    const Eigen::Matrix4d M = request.T_base_tool.matrix();
    for (int r = 0; r < 4; ++r) T.push_back({M(r, 0), M(r, 1), M(r, 2), M(r, 3)});
    nlohmann::json joints = nlohmann::json::array();
    for (Eigen::Index i = 0; i < request.q.size(); ++i) joints.push_back(request.q[i]);
    nlohmann::json msg = {{"type", "measure"},
                          {"id", id},
                          {"campaign_id", request.campaign_id},
                          {"waypoint", request.waypoint_id},
                          {"attempt", request.attempt},
                          {"try", t},
                          {"pose", {{"T_base_tool", T}}},
                          {"joints", joints},
                          {"data_dir", dir.string()}};
    const auto deadline = deadline_in(opt_.reply_timeout_s);
    std::string err;
    if (!send_all(sock_.get(), msg.dump() + "\n", deadline, err)) {
      o.message = "sending the request: " + err;
      return o;
    }
    std::string line;
    const ReadStatus st = read_line(sock_.get(), buffer_, line, deadline, err);
    if (st != ReadStatus::Line) {
      o.message = describe_read(st, err, opt_.reply_timeout_s, "reply");
      if (st == ReadStatus::Timeout) o.status = exec::MeasureStatus::Timeout;
      if (st == ReadStatus::TooLong) o.message = "garbage reply from the device: line longer than 1 MiB";
      if (st == ReadStatus::Closed && launched_) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        const std::string gone = launched_->exited();
        if (!gone.empty()) {
          o.message += " (the device program " + gone + ")";
          o.permanent = true;
        }
      }
      return o;
    }
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) return garbage("not JSON: '" + excerpt(line) + "'");
    if (!j.is_object()) return garbage("not a JSON object: '" + excerpt(line) + "'");
    const auto type = j.find("type");
    if (type == j.end() || !type->is_string()) return garbage("no string field 'type'");
    if (*type == "error") {
      o.message = "the device reported an error: " + j.value("message", std::string("(no message)"));
      return o;
    }
    if (*type != "result") return garbage("unexpected message type " + type->dump());
    const auto rid = j.find("id");
    if (rid == j.end() || !rid->is_number_integer()) return garbage("no integer field 'id'");
    if (rid->get<long long>() != id)
      return garbage(fmt::format("reply id {} does not match request id {}", rid->get<long long>(), id));
    const auto status = j.find("status");
    if (status == j.end() || !status->is_string()) return garbage("no string field 'status'");
    if (*status != "ok" && *status != "failed") return garbage("unknown status " + status->dump());
    const auto meta = j.find("metadata");
    if (meta != j.end() && !meta->is_object() && !meta->is_null()) return garbage("'metadata' is not an object");
    const auto message = j.find("message");
    if (message != j.end() && !message->is_string() && !message->is_null()) return garbage("'message' is not a string");
    const std::string device_message = message != j.end() && message->is_string() ? message->get<std::string>() : "";
    if (meta != j.end() && meta->is_object()) o.reply.metadata = *meta;
    if (*status == "failed") {
      o.message = "the device reported failure: " + (device_message.empty() ? "(no message)" : device_message);
      return o;
    }
    const auto files = j.find("files");
    if (files == j.end() || !files->is_array()) return garbage("no list field 'files'");
    for (const auto& f : *files) {
      if (!f.is_object()) return garbage("an entry of 'files' is not an object");
      const auto p = f.find("path");
      const auto h = f.find("sha256");
      if (p == f.end() || !p->is_string() || p->get<std::string>().empty())
        return garbage("a file entry has no string 'path'");
      if (h == f.end() || !h->is_string() || !is_hex64(h->get<std::string>()))
        return garbage("file '" + excerpt(p->get<std::string>()) + "' has no 64-hex-digit 'sha256'");
      const std::string rel = p->get<std::string>();
      const fs::path relp(rel);
      bool escapes = relp.is_absolute();
      for (const auto& part : relp)
        if (part == "..") escapes = true;
      if (escapes) {
        o.message = "file '" + rel + "' is not a path inside data_dir";
        return o;
      }
      const fs::path full = dir / relp;
      std::error_code ec;
      if (!fs::is_regular_file(full, ec)) {
        o.message = "file '" + rel + "' reported by the device does not exist in " + dir.string();
        return o;
      }
      std::string actual;
      try {
        actual = sha256_file(full.string());
      } catch (const std::exception& e) {
        o.message = "file '" + rel + "': " + e.what();
        return o;
      }
      const std::string claimed = lower(h->get<std::string>());
      if (actual != claimed) {
        o.message =
            fmt::format("file '{}': sha256 mismatch: the device reported {}, the file has {}", rel, claimed, actual);
        return o;
      }
      o.reply.files.push_back({rel, actual});
    }
    o.status = exec::MeasureStatus::Ok;
    o.reply.status = exec::MeasureStatus::Ok;
    o.reply.message = device_message;
    return o;
  }

  ServiceDeviceOptions opt_;
  std::string host_;
  int port_ = 0;
  std::unique_ptr<LaunchedDevice> launched_;
  mutable std::mutex mutex_;
  std::string name_;
  double device_settle_s_ = 0.0;
  Fd sock_;
  std::string buffer_;
  long long next_id_ = 0;
};

}  // namespace

std::unique_ptr<exec::MeasurementDevice> make_service_device(const ServiceDeviceOptions& options) {
  options.validate();
  return std::make_unique<ServiceDevice>(options);
}

}  // namespace metrobot::dev
