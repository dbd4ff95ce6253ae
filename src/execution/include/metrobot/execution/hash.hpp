#pragma once
// SHA-256 (OpenSSL EVP) of strings and files, as lowercase hex.
#include <string>

namespace metrobot::exec {

std::string sha256_hex(const std::string& data);
/// SHA-256 of a file's content; std::runtime_error if it cannot be read.
std::string sha256_file(const std::string& path);

}  // namespace metrobot::exec
