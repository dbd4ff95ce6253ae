#pragma once
// SHA-256 (OpenSSL EVP) of strings and files, as lowercase hex: the one
// digest of the project (journal checksums, data-file hashes, definition and
// input hashes, the measurement-service protocol's file hashes).
#include <string>

namespace metrobot {

std::string sha256_hex(const std::string& data);
/// SHA-256 of a file's content, read in chunks; std::runtime_error naming the
/// path if it cannot be opened or read.
std::string sha256_file(const std::string& path);

}  // namespace metrobot
