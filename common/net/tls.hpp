#pragma once
// TLS material helpers.

#include <string>

namespace paxsense::tls {

struct CertPaths {
  std::string cert_file;
  std::string key_file;
};

// Makes a self-signed demo certificate (EC P-256, SAN localhost, 127.0.0.1, ::1; valid 825
// days) in dir as cert.pem and key.pem (key mode 0600), or reuses the pair already there.
// Creates dir if needed. Throws std::runtime_error with the reason on failure.
CertPaths ensure_self_signed(const std::string& dir);

// Lowercase hex SHA-256 of the DER SubjectPublicKeyInfo of the first certificate in a PEM file
// (the value to pin in an agent's "server_key_sha256").
std::string public_key_sha256_of_pem(const std::string& cert_file);

}  // namespace paxsense::tls
