#pragma once
// File helpers. Every result file is written atomically: to a temporary name
// in the same directory, fsynced, renamed over the target, then the directory
// is fsynced, so a crash leaves either the old or the new file, never half.
#include <string>

namespace metrobot {

/// Whole file as text; InputError (naming the path) if it cannot be read.
std::string read_text_file(const std::string& path);

/// Atomic write (temp + fsync + rename + directory fsync). Creates missing
/// parent directories. Throws std::runtime_error on I/O failure.
void write_file_atomic(const std::string& path, const std::string& content);

/// Writes all of `data` to the file descriptor (retrying short writes and
/// EINTR); std::runtime_error naming `what` on failure.
void write_all(int fd, const std::string& data, const std::string& what);

/// Creates a directory (and parents); InputError naming `field` (how the
/// caller names the path: a CLI passes its flag) if the path exists and is
/// not a directory or cannot be created.
void ensure_directory(const std::string& path, const std::string& field);

/// True for the temporary names write_file_atomic() uses (".NAME.tmp.PID..."):
/// they start with '.' and contain ".tmp.", so a resumed campaign can remove
/// what a crash left behind.
inline bool is_temp_file_name(const std::string& file_name) {
  return !file_name.empty() && file_name[0] == '.' && file_name.find(".tmp.") != std::string::npos;
}

}  // namespace metrobot
