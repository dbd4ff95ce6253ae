// A fake Universal Robots controller for the UR driver's tests (issue 13.1),
// written from the public protocol documents, independently of the driver:
// an RTDE server (protocol version 2: V, v, O, S, P, U and text messages M),
// a URScript receiver on the secondary client interface that parses movej /
// stopj and moves a simulated 6-joint arm at the commanded speed and
// acceleration (trapezoidal profile of the leading joint), and a dashboard
// server. The arm moves on its own clock, connected or not. Loopback only.
// Faults on demand, for the bad-peer tests:
//
//   fake_ur_controller --ports-file F [--log F] [--commands-log F] [--start-q a,b,c,d,e,f] [--time-scale 0.2]
//       [--protective-stop-every N] [--stop-segment 1] [--stop-fraction 0.5] [--unlock-delay 0.3]
//       [--refuse-version] [--not-found VARIABLE] [--garbage-after N] [--close-after N]
//       [--no-data] [--local-mode] [--ignore-programs] [--version 5.11.1.108]
//       [--robot-mode 7] [--safety-mode 1]   (RTDE's modes from the start, e.g. 3 POWER_OFF, 3 PROTECTIVE_STOP)
//       [--late-start S] [--late-start-every N]   (every Nth program starts S s (wall clock) after it came;
//                                                  a stopj or another program before then replaces it)
//
// It writes {"rtde": P, "script": P, "dashboard": P} to the ports file once
// listening (ephemeral ports), one JSON line per movej target received to the
// log ({"program": k, "q": [...]}), every command it receives to the
// commands log (one line each: "script: " and the message's first line, or
// "dashboard: " and the command; so a test sees anything sent, not only
// moves), and runs until killed.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <mutex>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

struct Args {
  std::string ports_file, log, commands_log;
  double q0[6] = {0, -1.57, 1.57, -1.57, -1.57, 0};
  double time_scale = 1, stop_fraction = 0.5, unlock_delay = 0.3;
  int protective_every = 0, stop_segment = 1, garbage_after = -1, close_after = -1;
  bool refuse_version = false, no_data = false, local_mode = false, ignore_programs = false;
  std::string not_found, version = "5.11.1.108";
  int robot_mode = 7, safety_mode = 1;  // RUNNING, NORMAL
  double late_start = 0;
  int late_every = 1;
};
Args args;

std::mutex commands_mu;
/// One line per command received, in the order they came (--commands-log).
void log_command(const std::string& where, const std::string& what) {
  if (args.commands_log.empty()) return;
  std::lock_guard<std::mutex> lock(commands_mu);
  std::ofstream(args.commands_log, std::ios::app) << where << ": " << what.substr(0, what.find('\n')) << "\n";
}

using Clock = std::chrono::steady_clock;
double now_s() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

// The arm.
struct Segment {
  double target[6], a, v;
};
std::mutex mu;
double q[6], qd[6];
int safety_mode = 1, robot_mode = 7;  // NORMAL, RUNNING
unsigned runtime_state = 1;           // STOPPED
std::deque<Segment> program;          // the running program's remaining movej
int programs = 0;
std::deque<Segment> pending;  // a program that starts late (--late-start)
double pending_at = 0;
int pending_number = 0, late_programs = 0;
bool stop_this_program = false;
double stop_time = 0;
// The segment being executed.
bool moving = false;
int seg_index = 0;  // 1-based index of the running segment in its program
double seg_start[6], seg_dist = 0, seg_t = 0, seg_T = 0, seg_ta = 0, seg_vp = 0, seg_a = 0;

void start_segment(const Segment& s) {
  double d = 0;
  for (int j = 0; j < 6; ++j) seg_start[j] = q[j], d = std::max(d, std::fabs(s.target[j] - q[j]));
  seg_dist = d;
  seg_a = s.a;
  seg_vp = std::min(s.v, std::sqrt(d * s.a));  // triangle when the move is short
  seg_ta = seg_vp / s.a;
  seg_T = seg_vp > 0 ? d / seg_vp + seg_ta : 0;
  seg_t = 0;
  moving = true;
  ++seg_index;
}

void run_program(std::deque<Segment> segs, int number) {
  program = std::move(segs);
  moving = false;
  seg_index = 0;
  runtime_state = 2;  // PLAYING
  stop_this_program = args.protective_every > 0 && number % args.protective_every == 0;
}

/// Advances the arm by dt (s of robot time).
void step(double dt) {
  std::lock_guard<std::mutex> lock(mu);
  for (double& v : qd) v = 0;
  if (!pending.empty() && now_s() >= pending_at) {
    run_program(std::move(pending), pending_number);
    pending.clear();
  }
  if (safety_mode != 1) return;
  if (!moving) {
    if (program.empty()) {
      runtime_state = 1;
      return;
    }
    start_segment(program.front());
  }
  const Segment& s = program.front();
  seg_t = std::min(seg_T, seg_t + dt);
  // distance along the leading joint at seg_t (trapezoid)
  const double t = seg_t, ta = seg_ta, T = seg_T;
  double x, v;
  if (t < ta)
    x = 0.5 * seg_a * t * t, v = seg_a * t;
  else if (t < T - ta)
    x = 0.5 * seg_a * ta * ta + seg_vp * (t - ta), v = seg_vp;
  else
    x = seg_dist - 0.5 * seg_a * (T - t) * (T - t), v = seg_a * (T - t);
  const double f = seg_dist > 0 ? std::min(1.0, x / seg_dist) : 1.0, fv = seg_dist > 0 ? v / seg_dist : 0.0;
  for (int j = 0; j < 6; ++j) {
    q[j] = seg_start[j] + f * (s.target[j] - seg_start[j]);
    qd[j] = fv * (s.target[j] - seg_start[j]);
  }
  if (stop_this_program && seg_index == args.stop_segment &&
      f >= args.stop_fraction) {  // a protective stop: the arm halts, the program ends
    safety_mode = 3;
    stop_time = now_s();
    program.clear();
    moving = false;
    stop_this_program = false;
    runtime_state = 1;
    for (double& w : qd) w = 0;
    return;
  }
  if (seg_t >= seg_T) {
    for (int j = 0; j < 6; ++j) q[j] = s.target[j], qd[j] = 0;
    program.pop_front();
    moving = false;
    if (program.empty()) runtime_state = 1;
  }
}

int listen_on(int& port) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  int one = 1;
  ::setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) < 0 || ::listen(s, 4) < 0) {
    std::perror("bind/listen");
    std::exit(1);
  }
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  port = ntohs(a.sin_port);
  return s;
}

bool read_n(int fd, std::string& out, size_t n) {
  out.clear();
  char buf[4096];
  while (out.size() < n) {
    const ssize_t r = ::recv(fd, buf, std::min(sizeof buf, n - out.size()), 0);
    if (r <= 0) return false;
    out.append(buf, size_t(r));
  }
  return true;
}
void send_str(int fd, const std::string& s) { ::send(fd, s.data(), s.size(), MSG_NOSIGNAL); }
std::string be16(unsigned v) { return {char((v >> 8) & 0xff), char(v & 0xff)}; }
std::string be32(uint32_t v) { return {char(v >> 24), char((v >> 16) & 0xff), char((v >> 8) & 0xff), char(v & 0xff)}; }
std::string be64(double d) {
  uint64_t u;
  std::memcpy(&u, &d, 8);
  std::string s;
  for (int b = 7; b >= 0; --b) s += char((u >> (8 * b)) & 0xff);
  return s;
}
void send_package(int fd, char type, const std::string& payload) {
  send_str(fd, be16(unsigned(payload.size() + 3)) + std::string(1, type) + payload);
}

/// One RTDE client: the handshake, then data packages at the recipe's frequency.
void serve_rtde(int c) {
  std::string h, p;
  double freq = 125;
  bool started = false;
  long sent = 0;
  double next = now_s();
  for (;;) {
    pollfd pf{c, POLLIN, 0};
    const int wait_ms = started ? std::max(0, int(1000 * (next - now_s()))) : 1000;
    if (::poll(&pf, 1, wait_ms) > 0) {
      if (!read_n(c, h, 3)) break;
      const unsigned size = (unsigned(uint8_t(h[0])) << 8) | uint8_t(h[1]);
      const char type = h[2];
      if (size < 3 || !read_n(c, p, size - 3)) break;
      if (type == 'V') {
        const unsigned v = (unsigned(uint8_t(p[0])) << 8) | uint8_t(p[1]);
        send_package(c, 'V', std::string(1, char(!args.refuse_version && v == 2)));
      } else if (type == 'v') {
        unsigned part[4] = {0, 0, 0, 0};
        std::sscanf(args.version.c_str(), "%u.%u.%u.%u", &part[0], &part[1], &part[2], &part[3]);
        send_package(c, 'v', be32(part[0]) + be32(part[1]) + be32(part[2]) + be32(part[3]));
      } else if (type == 'O') {
        uint64_t u = 0;
        for (int b = 0; b < 8; ++b) u = (u << 8) | uint8_t(p[size_t(b)]);
        std::memcpy(&freq, &u, 8);
        std::string types;
        std::stringstream names(p.substr(8));
        for (std::string n; std::getline(names, n, ',');) {
          std::string t = n == "timestamp"                                                ? "DOUBLE"
                          : n == "actual_q" || n == "actual_qd" || n == "actual_TCP_pose" ? "VECTOR6D"
                          : n == "robot_mode" || n == "safety_mode"                       ? "INT32"
                          : n == "runtime_state"                                          ? "UINT32"
                                                                                          : "NOT_FOUND";
          if (n == args.not_found) t = "NOT_FOUND";
          types += (types.empty() ? "" : ",") + t;
        }
        send_package(c, 'O', std::string(1, char(1)) + types);
      } else if (type == 'S') {
        std::string msg = "metrobot fake controller", src = "fake";
        send_package(
            c, 'M',
            std::string(1, char(msg.size())) + msg + std::string(1, char(src.size())) + src + std::string(1, char(3)));
        send_package(c, 'S', std::string(1, char(1)));
        started = true;
        next = now_s();
      } else if (type == 'P') {
        send_package(c, 'P', std::string(1, char(1)));
        started = false;
      }
      continue;
    }
    if (!started || args.no_data) {
      next = now_s() + 1.0 / freq;
      continue;
    }
    const double dt = 1.0 / freq;
    std::string d(1, char(1));
    {
      std::lock_guard<std::mutex> lock(mu);
      d += be64(now_s());
      for (const double* v : {q, qd, q})  // the TCP pose is not simulated: the joints stand in
        for (int j = 0; j < 6; ++j) d += be64(v[j]);
      d += be32(uint32_t(robot_mode)) + be32(uint32_t(safety_mode)) + be32(runtime_state);
    }
    if (args.garbage_after >= 0 && sent >= args.garbage_after) {
      send_str(c, std::string("\x00\x02garbage-bytes-here", 19));
      ::sleep(2);
      break;
    }
    if (args.close_after >= 0 && sent >= args.close_after) break;
    send_package(c, 'U', d);
    ++sent;
    next += dt;
  }
  ::close(c);
}

/// URScript on the secondary interface: a program of movej lines, or stopj.
void serve_script(int c) {
  std::string text;
  char buf[4096];
  const std::regex movej(R"(movej\(\[([^\]]*)\]\s*,\s*a\s*=\s*([-+0-9.eE]+)\s*,\s*v\s*=\s*([-+0-9.eE]+)\s*\))");
  for (;;) {
    const ssize_t r = ::recv(c, buf, sizeof buf, 0);
    if (r <= 0) break;
    text.append(buf, size_t(r));
    for (;;) {
      if (text.rfind("stopj", 0) == 0) {
        const size_t e = text.find('\n');
        if (e == std::string::npos) break;
        log_command("script", text.substr(0, e));
        std::lock_guard<std::mutex> lock(mu);
        program.clear();
        pending.clear();  // a program that had not started yet never will
        moving = false;
        runtime_state = 1;
        text.erase(0, e + 1);
        continue;
      }
      const size_t end = text.find("\nend\n");
      if (text.rfind("def ", 0) != 0 || end == std::string::npos) break;
      const std::string body = text.substr(0, end);
      text.erase(0, end + 5);
      log_command("script", body);
      std::deque<Segment> segs;
      for (std::sregex_iterator it(body.begin(), body.end(), movej), e; it != e; ++it) {
        Segment s;
        std::stringstream list((*it)[1].str());
        int j = 0;
        for (std::string t; std::getline(list, t, ',') && j < 6;) s.target[j++] = std::strtod(t.c_str(), nullptr);
        s.a = std::strtod((*it)[2].str().c_str(), nullptr);
        s.v = std::strtod((*it)[3].str().c_str(), nullptr);
        segs.push_back(s);
      }
      std::lock_guard<std::mutex> lock(mu);
      ++programs;
      if (!args.log.empty()) {
        std::ofstream log(args.log, std::ios::app);
        for (const auto& s : segs) {
          log << "{\"program\": " << programs << ", \"q\": [";
          char num[64];
          for (int j = 0; j < 6; ++j) std::snprintf(num, sizeof num, "%s%.17g", j ? ", " : "", s.target[j]), log << num;
          log << "]}\n";
        }
      }
      // Not run in a protective stop, in Local mode, or (--ignore-programs) at all: a URScript error, say.
      if (safety_mode != 1 || args.local_mode || args.ignore_programs) continue;
      pending.clear();  // a new program replaces one that has not started
      if (args.late_start > 0 && programs % args.late_every == 0) {
        pending = segs;
        pending_at = now_s() + args.late_start;
        pending_number = programs;
        ++late_programs;
        continue;
      }
      run_program(segs, programs);
    }
  }
  ::close(c);
}

void serve_dashboard(int c) {
  send_str(c, "Connected: Universal Robots Dashboard Server\n");
  std::string text;
  char buf[1024];
  for (;;) {
    const ssize_t r = ::recv(c, buf, sizeof buf, 0);
    if (r <= 0) break;
    text.append(buf, size_t(r));
    for (size_t e; (e = text.find('\n')) != std::string::npos;) {
      const std::string cmd = text.substr(0, e);
      text.erase(0, e + 1);
      log_command("dashboard", cmd);
      std::string reply;
      std::lock_guard<std::mutex> lock(mu);
      if (cmd == "robotmode") {
        reply = robot_mode == 7 ? "Robotmode: RUNNING" : "Robotmode: IDLE";
      } else if (cmd == "safetystatus") {
        reply = safety_mode == 1 ? "Safetystatus: NORMAL" : "Safetystatus: PROTECTIVE_STOP";
      } else if (cmd == "close safety popup") {
        reply = "closing safety popup";
      } else if (cmd == "unlock protective stop") {
        if (safety_mode != 3) {
          reply = "Protective stop releasing";
        } else if (now_s() - stop_time < args.unlock_delay) {
          reply =
              "Cannot unlock protective stop until 5s after occurrence. Always inspect cause of protective stop "
              "before unlocking";
        } else {
          safety_mode = 1;
          reply = "Protective stop releasing";
        }
      } else if (cmd == "is in remote control") {
        reply = args.local_mode ? "false" : "true";
      } else if (cmd == "power on") {
        reply = "Powering on";
      } else if (cmd == "brake release") {
        reply = "Brake releasing";
      } else if (cmd == "stop") {
        program.clear(), moving = false, runtime_state = 1;
        reply = "Stopped";
      } else {
        reply = "could not understand: '" + cmd + "'";
      }
      send_str(c, reply + "\n");
    }
  }
  ::close(c);
}

void accept_loop(int s, void (*serve)(int)) {
  for (;;) {
    const int c = ::accept(s, nullptr, nullptr);
    if (c < 0) continue;
    int one = 1;
    ::setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    std::thread(serve, c).detach();
  }
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (a == "--ports-file")
      args.ports_file = next();
    else if (a == "--log")
      args.log = next();
    else if (a == "--commands-log")
      args.commands_log = next();
    else if (a == "--time-scale")
      args.time_scale = std::atof(next().c_str());
    else if (a == "--protective-stop-every")
      args.protective_every = std::atoi(next().c_str());
    else if (a == "--stop-segment")
      args.stop_segment = std::atoi(next().c_str());
    else if (a == "--stop-fraction")
      args.stop_fraction = std::atof(next().c_str());
    else if (a == "--unlock-delay")
      args.unlock_delay = std::atof(next().c_str());
    else if (a == "--refuse-version")
      args.refuse_version = true;
    else if (a == "--not-found")
      args.not_found = next();
    else if (a == "--garbage-after")
      args.garbage_after = std::atoi(next().c_str());
    else if (a == "--close-after")
      args.close_after = std::atoi(next().c_str());
    else if (a == "--local-mode")
      args.local_mode = true;
    else if (a == "--late-start")
      args.late_start = std::atof(next().c_str());
    else if (a == "--late-start-every")
      args.late_every = std::max(1, std::atoi(next().c_str()));
    else if (a == "--ignore-programs")
      args.ignore_programs = true;
    else if (a == "--no-data")
      args.no_data = true;
    else if (a == "--version")
      args.version = next();
    else if (a == "--robot-mode")
      args.robot_mode = std::atoi(next().c_str());
    else if (a == "--safety-mode")
      args.safety_mode = std::atoi(next().c_str());
    else if (a == "--start-q") {
      std::stringstream list(next());
      int j = 0;
      for (std::string t; std::getline(list, t, ',') && j < 6;) args.q0[j++] = std::strtod(t.c_str(), nullptr);
    } else {
      std::fprintf(stderr, "fake_ur_controller: unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  for (int j = 0; j < 6; ++j) q[j] = args.q0[j], qd[j] = 0;
  robot_mode = args.robot_mode;
  safety_mode = args.safety_mode;
  int pr = 0, ps = 0, pd = 0;
  const int sr = listen_on(pr), ss = listen_on(ps), sd = listen_on(pd);
  {
    const std::string tmp = args.ports_file + ".tmp";
    std::ofstream(tmp) << "{\"rtde\": " << pr << ", \"script\": " << ps << ", \"dashboard\": " << pd << "}\n";
    std::rename(tmp.c_str(), args.ports_file.c_str());
  }
  // The arm moves on its own clock, whoever is connected (a real controller finishes a program its client
  // abandoned).
  std::thread([] {
    constexpr double dt = 0.002;
    for (double next = now_s();; next += dt) {
      step(dt / args.time_scale);
      std::this_thread::sleep_for(std::chrono::duration<double>(std::max(0.0, next + dt - now_s())));
    }
  }).detach();
  std::thread(accept_loop, ss, serve_script).detach();
  std::thread(accept_loop, sd, serve_dashboard).detach();
  accept_loop(sr, serve_rtde);
}
