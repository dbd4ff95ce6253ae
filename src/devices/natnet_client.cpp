// The NatNet client (natnet_client.hpp): UDP sockets, the connect handshake,
// the receiver thread and its frames. The packet layouts are natnet_parse.cpp's.
#include "metrobot/devices/natnet_client.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "device_options.hpp"
#include "metrobot/core/config_json.hpp"
#include "metrobot/core/error.hpp"
#include "service_socket.hpp"

namespace metrobot::dev {

using namespace detail;

namespace {

// Message ids (NatNet's packet header).
constexpr std::uint16_t kConnect = 0, kServerInfo = 1, kResponse = 3, kRequestModelDef = 4, kModelDef = 5,
                        kFrameOfData = 7, kMessageString = 8, kKeepAlive = 10, kUnrecognizedRequest = 100;
constexpr std::size_t kMaxDatagram = 65535;
constexpr double kResendS = 0.25;     ///< NAT_CONNECT and NAT_REQUEST_MODELDEF are sent again this often
constexpr double kKeepAliveS = 1.0;   ///< unicast: NAT_KEEPALIVE this often
constexpr int kBadPacketsToFail = 5;  ///< bad packets in a row that put the link in error
constexpr std::size_t kKeptFrames = 1024;

double now_s() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

std::string packet(std::uint16_t id, const std::string& payload) {
  std::string p;
  p += char(id & 0xff);
  p += char(id >> 8);
  p += char(payload.size() & 0xff);
  p += char(payload.size() >> 8);
  return p + payload;
}

/// NAT_CONNECT's payload: the client's name (256 bytes), its version and the
/// NatNet version it reads (4 bytes each), "subscribed data only" (no) and
/// the bitstream version requested (0.0.0.0: whatever the server streams).
std::string connect_payload() {
  std::string p(256, '\0');
  std::memcpy(p.data(), "metrobot", 8);
  p += std::string{0, 1, 0, 0};  // metrobot 0.1
  p += std::string{4, 1, 0, 0};  // reads NatNet up to 4.1 (and later 4.x)
  p += '\0';
  p += std::string(4, '\0');
  return p;
}

sockaddr_in ipv4(const std::string& address, int port, const char* field) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(std::uint16_t(port));
  if (::inet_pton(AF_INET, address.c_str(), &a.sin_addr) != 1)
    throw InputError("", 0, field, "must be an IPv4 address (a dotted quad)", address);
  return a;
}

std::string text_of(const sockaddr_in& a) {
  char buf[INET_ADDRSTRLEN] = {0};
  ::inet_ntop(AF_INET, &a.sin_addr, buf, sizeof buf);
  return fmt::format("{}:{}", buf, ntohs(a.sin_port));
}

Fd udp_socket(const sockaddr_in& bind_to, bool reuse, std::string& err) {
  Fd s(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!s) {
    err = "socket: " + errno_text(errno);
    return {};
  }
  int one = 1, size = 1 << 21;
  if (reuse) ::setsockopt(s.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  ::setsockopt(s.get(), SOL_SOCKET, SO_RCVBUF, &size, sizeof size);
  if (::bind(s.get(), reinterpret_cast<const sockaddr*>(&bind_to), sizeof bind_to) < 0) {
    err = fmt::format("bind {}: {}", text_of(bind_to), errno_text(errno));
    return {};
  }
  return s;
}

/// A text for a NAT_MESSAGESTRING or NAT_RESPONSE payload (printable, at most 200 characters).
std::string printable(std::span<const std::uint8_t> p) {
  std::string out;
  for (std::uint8_t c : p.first(std::min<std::size_t>(p.size(), 200))) {
    if (c == 0) break;
    out += std::isprint(c) ? char(c) : '?';
  }
  return out;
}

}  // namespace

template <class A>
void NatNetOptions::serialize(A& a) {
  std::string type = "natnet";
  a("type", type, "device type");
  a("server_address", server_address, "the PC running Motive (IPv4)");
  a("local_address", local_address, "this PC's address on the tracker's network (IPv4); every socket binds to it");
  a("command_port", command_port, "Motive's command port (1510)");
  a("data_port", data_port, "Motive's data port (1511)");
  a("multicast_group", multicast_group, "Motive's multicast interface (239.255.42.99)");
  a("multicast", multicast, "Motive's transmission type is Multicast (false: Unicast)");
  a("connect_timeout_s", connect_timeout_s, "wait this long for NAT_SERVERINFO and NAT_MODELDEF (s)");
  a("frame_timeout_s", frame_timeout_s, "no frame for this long: the tracker is lost (s)");
}

void NatNetOptions::validate() const {
  ipv4(server_address, 0, "tracker.server_address");
  ipv4(local_address, 0, "tracker.local_address");
  const sockaddr_in g = ipv4(multicast_group, 0, "tracker.multicast_group");
  if (multicast && (ntohl(g.sin_addr.s_addr) >> 28) != 0xe)
    throw InputError("", 0, "tracker.multicast_group", "must be a multicast address (224.0.0.0 to 239.255.255.255)",
                     multicast_group);
  if (command_port < 1 || command_port > 65535)
    throw InputError("", 0, "tracker.command_port", "must be a UDP port (1-65535)", fmt::format("{}", command_port));
  if (data_port < 0 || data_port > 65535)
    throw InputError("", 0, "tracker.data_port", "must be a UDP port (1-65535, or 0 for any)",
                     fmt::format("{}", data_port));
  check_positive(connect_timeout_s, "tracker.connect_timeout_s");
  check_positive(frame_timeout_s, "tracker.frame_timeout_s");
}

NatNetOptions NatNetOptions::from_json(const nlohmann::json& section, const std::string& config_path) {
  NatNetOptions o = read_options<NatNetOptions>(section, "tracker", config_path, "the NatNet tracker");
  try {
    o.validate();
  } catch (const InputError& e) {
    throw InputError(config_path, 0, e.field(), e.message(), e.value());
  }
  return o;
}

nlohmann::json NatNetOptions::to_json() const { return config::write_json_config(*this); }

struct NatNetClient::Impl {
  NatNetOptions opt;
  std::string where;
  sockaddr_in server{};
  in_addr server_ip{};
  Fd command, data;
  NatNetServerInfo info;

  mutable std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::pair<long, NatNetFrame>> frames;  ///< (arrival number, frame), the last kKeptFrames
  long received = 0;                                ///< frames received so far
  NatNetModels models;
  long models_received = 0;
  std::string models_error;  ///< why the last NAT_MODELDEF was rejected
  NatNetLinkStatus status;
  int bad_in_a_row = 0;
  double last_frame_s = 0;
  std::atomic<bool> closing{false};
  std::thread reader;

  void send(std::uint16_t id, const std::string& payload) {
    const std::string p = packet(id, payload);
    if (::sendto(command.get(), p.data(), p.size(), 0, reinterpret_cast<const sockaddr*>(&server), sizeof server) < 0)
      spdlog::debug("{}: sendto: {}", where, errno_text(errno));
  }
  void bind_sockets();
  void handshake();
  void read_loop();
  void drain(int fd, std::vector<std::uint8_t>& buf);
  void handle(std::span<const std::uint8_t> datagram);
  void bad_packet(const std::string& why);  ///< with the mutex held
  void check_silence();
};

void NatNetClient::Impl::bind_sockets() {
  std::string err;
  command = udp_socket(ipv4(opt.local_address, 0, "tracker.local_address"), false, err);
  if (!command) throw InputError("", 0, "tracker", fmt::format("{}: command socket: {}", where, err));
  if (opt.multicast) {
    // A socket bound to the local unicast address does not see group datagrams: it binds the group.
    data = udp_socket(ipv4(opt.multicast_group, opt.data_port, "tracker.multicast_group"), true, err);
    if (!data) throw InputError("", 0, "tracker", fmt::format("{}: data socket: {}", where, err));
    ip_mreq m{};
    m.imr_multiaddr = ipv4(opt.multicast_group, 0, "tracker.multicast_group").sin_addr;
    m.imr_interface = ipv4(opt.local_address, 0, "tracker.local_address").sin_addr;
    if (::setsockopt(data.get(), IPPROTO_IP, IP_ADD_MEMBERSHIP, &m, sizeof m) < 0)
      throw InputError(
          "", 0, "tracker",
          fmt::format("{}: joining {} on {}: {}", where, opt.multicast_group, opt.local_address, errno_text(errno)));
    return;
  }
  // Unicast frames come to the command socket; an older server's go to the data port, if it is free.
  data = udp_socket(ipv4(opt.local_address, opt.data_port, "tracker.local_address"), true, err);
  if (!data) spdlog::info("{}: no data socket ({}); frames come to the command socket", where, err);
}

void NatNetClient::Impl::handshake() {
  const auto deadline = deadline_in(opt.connect_timeout_s);
  std::vector<std::uint8_t> buf(kMaxDatagram + 1);
  double next_send = 0;
  for (;;) {
    if (now_s() >= next_send) {
      send(kConnect, connect_payload());
      next_send = now_s() + kResendS;
    }
    const int left = ms_left(deadline);
    if (left == 0)
      throw InputError("", 0, "tracker",
                       fmt::format("{}: no reply to NAT_CONNECT within {:g} s (is Motive running there, streaming "
                                   "with Broadcast Frame Data on, on this command port?)",
                                   where, opt.connect_timeout_s));
    pollfd p{command.get(), POLLIN, 0};
    if (::poll(&p, 1, std::min(left, int(kResendS * 1000))) <= 0) continue;
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t n = ::recvfrom(command.get(), buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (n <= 0 || from.sin_addr.s_addr != server_ip.s_addr) continue;
    std::uint16_t id = 0;
    std::span<const std::uint8_t> payload;
    std::string why;
    if (!split_natnet_packet({buf.data(), std::size_t(n)}, id, payload, why))
      throw InputError("", 0, "tracker", fmt::format("{}: reply to NAT_CONNECT: {}", where, why));
    if (id != kServerInfo) continue;  // a frame from an earlier session, say
    if (!parse_natnet_server_info(payload, info, why))
      throw InputError("", 0, "tracker", fmt::format("{}: NAT_SERVERINFO: {}", where, why));
    return;
  }
}

void NatNetClient::Impl::bad_packet(const std::string& why) {
  ++status.bad_packets;
  status.last_bad_packet = why;
  if (++bad_in_a_row >= kBadPacketsToFail)
    status.error = fmt::format("tracker: garbage from NatNet at {}: {} bad packets in a row, the last: {}",
                               text_of(server), bad_in_a_row, why);
  changed.notify_all();
}

void NatNetClient::Impl::handle(std::span<const std::uint8_t> datagram) {
  std::uint16_t id = 0;
  std::span<const std::uint8_t> payload;
  std::string why;
  if (!split_natnet_packet(datagram, id, payload, why)) {
    std::lock_guard<std::mutex> lock(mutex);
    return bad_packet(why);
  }
  if (id == kFrameOfData) {
    NatNetFrame f;
    const bool ok = parse_natnet_frame(payload, info.natnet_version, f, why);
    std::lock_guard<std::mutex> lock(mutex);
    if (!ok) return bad_packet("NAT_FRAMEOFDATA: " + why);
    f.received_s = now_s();
    last_frame_s = f.received_s;
    bad_in_a_row = 0;
    status.error.clear();
    ++status.frames;
    frames.emplace_back(++received, std::move(f));
    if (frames.size() > kKeptFrames) frames.pop_front();
    changed.notify_all();
  } else if (id == kModelDef) {
    NatNetModels m;
    const bool ok = parse_natnet_models(payload, info.natnet_version, m, why);
    std::lock_guard<std::mutex> lock(mutex);
    if (!ok) {
      models_error = "NAT_MODELDEF: " + why;
      return bad_packet(models_error);
    }
    models = std::move(m);
    ++models_received;
    changed.notify_all();
  } else if (id == kMessageString || id == kResponse) {
    spdlog::info("{} says: {}", where, printable(payload));
  } else if (id == kUnrecognizedRequest) {
    spdlog::warn("{}: the server did not recognise a request", where);
  } else if (id != kServerInfo) {
    std::lock_guard<std::mutex> lock(mutex);
    bad_packet(fmt::format("garbage: message id {} ({} bytes)", id, payload.size()));
  }
}

void NatNetClient::Impl::drain(int fd, std::vector<std::uint8_t>& buf) {
  for (;;) {
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t n = ::recvfrom(fd, buf.data(), buf.size(), MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &len);
    if (n < 0) return;  // EAGAIN, or an ICMP error reported on the socket: nothing to read
    if (from.sin_addr.s_addr != server_ip.s_addr) continue;  // not the tracker
    if (std::size_t(n) > kMaxDatagram) {
      std::lock_guard<std::mutex> lock(mutex);
      bad_packet("garbage: a datagram longer than NatNet's 65535 bytes");
      continue;
    }
    handle({buf.data(), std::size_t(n)});
  }
}

void NatNetClient::Impl::check_silence() {
  std::lock_guard<std::mutex> lock(mutex);
  status.since_last_frame_s = now_s() - last_frame_s;
  if (status.since_last_frame_s <= opt.frame_timeout_s || !status.error.empty()) return;
  status.error = fmt::format(
      "tracker: no NatNet frames from {} for {:.1f} s (Motive's Streaming pane: is Broadcast "
      "Frame Data on, to this PC?)",
      text_of(server), opt.frame_timeout_s);
  if (bad_in_a_row > 0)
    status.error += fmt::format("; {} bad packets, the last: {}", bad_in_a_row, status.last_bad_packet);
  changed.notify_all();
}

void NatNetClient::Impl::read_loop() {
  std::vector<std::uint8_t> buf(kMaxDatagram + 1);
  double next_keepalive = now_s() + kKeepAliveS;
  while (!closing) {
    check_silence();
    if (!opt.multicast && now_s() >= next_keepalive) {
      send(kKeepAlive, "");
      next_keepalive = now_s() + kKeepAliveS;
    }
    pollfd p[2] = {{command.get(), POLLIN, 0}, {data ? data.get() : -1, POLLIN, 0}};
    if (::poll(p, 2, 20) <= 0) continue;
    for (const pollfd& q : p)
      if (q.fd >= 0 && (q.revents & (POLLIN | POLLERR))) drain(q.fd, buf);
  }
}

NatNetClient::NatNetClient(NatNetOptions options) : opt_(std::move(options)), impl_(std::make_unique<Impl>()) {
  opt_.validate();
  Impl& I = *impl_;
  I.opt = opt_;
  I.server = ipv4(opt_.server_address, opt_.command_port, "tracker.server_address");
  I.server_ip = I.server.sin_addr;
  I.where = where();
  I.bind_sockets();
  I.handshake();
  const NatNetVersion& v = I.info.natnet_version;
  if (!natnet_version_supported(v))
    throw InputError("", 0, "tracker",
                     fmt::format("{}: the server ({} {}) streams NatNet {}; metrobot reads NatNet 3.x and 4.x "
                                 "(Motive 2.0 and later)",
                                 I.where, I.info.application, I.info.application_version.text(), v.text()));
  I.last_frame_s = now_s();
  I.reader = std::thread([&I] { I.read_loop(); });
  try {
    request_models();
  } catch (...) {
    I.closing = true;  // the destructor does not run for a constructor that throws
    I.reader.join();
    throw;
  }
  spdlog::info("{}: {} {}, NatNet {}, {} rigid bodies", I.where, I.info.application, I.info.application_version.text(),
               v.text(), I.models.rigid_bodies.size());
}

NatNetClient::~NatNetClient() {
  impl_->closing = true;
  if (impl_->reader.joinable()) impl_->reader.join();
}

std::string NatNetClient::where() const {
  return fmt::format("tracker (NatNet at {}:{})", opt_.server_address, opt_.command_port);
}

const NatNetServerInfo& NatNetClient::server_info() const { return impl_->info; }

NatNetModels NatNetClient::models() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->models;
}

NatNetModels NatNetClient::request_models() {
  Impl& I = *impl_;
  const auto deadline = deadline_in(opt_.connect_timeout_s);
  std::unique_lock<std::mutex> lock(I.mutex);
  const long before = I.models_received;
  I.models_error.clear();
  while (I.models_received == before) {
    lock.unlock();
    I.send(kRequestModelDef, "");
    lock.lock();
    const int left = ms_left(deadline);
    if (left == 0)
      throw InputError(
          "", 0, "tracker",
          fmt::format("{}: no model definitions within {:g} s{}", I.where, opt_.connect_timeout_s,
                      I.models_error.empty() ? " (no reply to NAT_REQUEST_MODELDEF)" : ": " + I.models_error));
    I.changed.wait_for(lock, std::chrono::milliseconds(std::min(left, int(kResendS * 1000))),
                       [&] { return I.models_received != before; });
  }
  return I.models;
}

bool NatNetClient::wait_frame(long after_frame_number, double timeout_s, NatNetFrame& frame, std::string& why) {
  Impl& I = *impl_;
  std::unique_lock<std::mutex> lock(I.mutex);
  auto fresh = [&] { return !I.frames.empty() && I.frames.back().second.frame_number > after_frame_number; };
  I.changed.wait_for(lock, std::chrono::duration<double>(timeout_s),
                     [&] { return fresh() || !I.status.error.empty(); });
  if (fresh()) {
    frame = I.frames.back().second;
    return true;
  }
  why = !I.status.error.empty() ? I.status.error
                                : fmt::format("tracker: no NatNet frame after frame {} within {:g} s from {}",
                                              after_frame_number, timeout_s, text_of(I.server));
  return false;
}

bool NatNetClient::next_frames(int n, double timeout_s, std::vector<NatNetFrame>& frames, std::string& why) {
  MB_EXPECT(n >= 0 && std::size_t(n) <= kKeptFrames, fmt::format("next_frames: n = {} (at most {})", n, kKeptFrames));
  Impl& I = *impl_;
  frames.clear();
  std::unique_lock<std::mutex> lock(I.mutex);
  const long start = I.received;
  const bool ok = I.changed.wait_for(lock, std::chrono::duration<double>(timeout_s),
                                     [&] { return I.received >= start + n || !I.status.error.empty(); });
  for (const auto& [k, f] : I.frames)
    if (k > start && k <= start + n) frames.push_back(f);
  if (ok && I.received >= start + n) return true;
  why = !I.status.error.empty() ? I.status.error
                                : fmt::format("tracker: {} of {} NatNet frames within {:g} s from {}", frames.size(), n,
                                              timeout_s, text_of(I.server));
  return false;
}

NatNetLinkStatus NatNetClient::status() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  NatNetLinkStatus s = impl_->status;
  s.since_last_frame_s = now_s() - impl_->last_frame_s;
  return s;
}

}  // namespace metrobot::dev

namespace metrobot::dev {
// The tracker's keys inside another section (the natnet device's, natnet_device.cpp).
template void NatNetOptions::serialize(config::JsonReader&);
template void NatNetOptions::serialize(config::JsonWriter&);
}  // namespace metrobot::dev
