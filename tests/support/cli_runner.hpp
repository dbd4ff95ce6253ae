#pragma once
// Runs the metrobot binary (METROBOT_BINARY, set by tests/CMakeLists.txt) the
// way a user does: the one CLI runner of the test suite. Header-only, no
// metrobot dependency.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace testsupport {

struct CliResult {
  int status;       ///< exit status, 128 + signal when killed, -1 otherwise
  std::string out;  ///< stdout (with stderr interleaved for run_cli_merged)
  std::string err;  ///< stderr (empty for run_cli_merged)
};

namespace detail {
inline std::string scratch_base() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "metrobot-cli-XXXXXX").string();
  if (!::mkdtemp(tmpl.data())) std::abort();
  return tmpl;
}
inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
inline int decode_status(int st) {
  if (WIFEXITED(st)) return WEXITSTATUS(st);
  if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
  return -1;
}
}  // namespace detail

/// Starts the metrobot binary with args; stdout/stderr to files. Returns the pid.
inline pid_t spawn_cli(const std::vector<std::string>& args, const std::string& out_file, const std::string& err_file) {
  pid_t pid = ::fork();
  if (pid == 0) {
    int o = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int e = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1);
    ::dup2(e, 2);
    std::vector<char*> argv;
    std::string bin = METROBOT_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(bin.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

/// Exit status, or 128 + signal number when killed.
inline int wait_status(pid_t pid) {
  int st = 0;
  ::waitpid(pid, &st, 0);
  return detail::decode_status(st);
}

/// `metrobot ARGS...` (no shell); stdout and stderr kept apart.
inline CliResult run_cli(const std::vector<std::string>& args) {
  const std::string d = detail::scratch_base();
  pid_t pid = spawn_cli(args, d + "/out", d + "/err");
  CliResult r{wait_status(pid), detail::slurp(d + "/out"), detail::slurp(d + "/err")};
  std::filesystem::remove_all(d);
  return r;
}

/// The same with the arguments in one line, split at white space (no quoting).
inline CliResult run_cli(const std::string& args) {
  std::vector<std::string> v;
  std::istringstream ss(args);
  for (std::string a; ss >> a;) v.push_back(a);
  return run_cli(v);
}

/// `metrobot ARGS` through /bin/sh (ARGS may quote and redirect); stdout and
/// stderr kept apart.
inline CliResult run_cli_shell(const std::string& args) {
  const std::string d = detail::scratch_base();
  const int st = std::system((std::string(METROBOT_BINARY) + " " + args + " >" + d + "/out 2>" + d + "/err").c_str());
  CliResult r{detail::decode_status(st), detail::slurp(d + "/out"), detail::slurp(d + "/err")};
  std::filesystem::remove_all(d);
  return r;
}

/// `metrobot ARGS 2>&1` through /bin/sh: stdout and stderr in `out`, in the
/// order they were written.
inline CliResult run_cli_merged(const std::string& args) {
  const std::string d = detail::scratch_base();
  const int st = std::system((std::string(METROBOT_BINARY) + " " + args + " >" + d + "/out 2>&1").c_str());
  CliResult r{detail::decode_status(st), detail::slurp(d + "/out"), ""};
  std::filesystem::remove_all(d);
  return r;
}

/// A fresh, empty scratch folder for one test: metrobot_PREFIX_NAME_PID.
inline std::filesystem::path scratch_dir(const std::string& prefix, const std::string& name) {
  const auto d =
      std::filesystem::temp_directory_path() / ("metrobot_" + prefix + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// Runs `metrobot --quiet ARGS` through the shell; the exit status, stderr in *err.
inline int run_quiet(const std::string& args, std::string* err = nullptr) {
  const auto r = run_cli_shell("--quiet " + args);
  if (err) *err = r.err;
  return r.status;
}

}  // namespace testsupport
