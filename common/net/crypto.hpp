#pragma once
// Small cryptographic helpers over OpenSSL: secrets, hashes, comparisons.
// All functions are thread-safe. Failures of the system random generator throw std::runtime_error.

#include <cstddef>
#include <string>
#include <string_view>

namespace paxsense::crypto {

// A random secret of `bytes` bytes, base64url without padding (32 bytes → 43 chars).
std::string random_token(std::size_t bytes = 32);
// Lowercase hex SHA-256 of data.
std::string sha256_hex(std::string_view data);
// Constant-time equality for equal-length strings (false, in constant time, if lengths differ).
bool constant_time_equal(std::string_view a, std::string_view b);

}  // namespace paxsense::crypto
