// The credentials of a job that runs elsewhere: a random bearer token made at submission (only
// its SHA-256 is stored), SHA-256 for tokens and uploaded files, and a comparison of digests
// that takes the same time wherever they differ.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace server {

// 32 random bytes from the system's CSPRNG as 64 hex digits.
std::string NewJobToken();
// Lower-case hex SHA-256 of `data`.
std::string Sha256Hex(const void* data, size_t size);
inline std::string Sha256Hex(const std::string& data) {
  return Sha256Hex(data.data(), data.size());
}
bool SameDigest(const std::string& a, const std::string& b);

}  // namespace server
