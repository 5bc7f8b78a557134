#pragma once
// TLS material helpers.

#include <cstdint>
#include <string>

namespace paxsense::tls {

struct CertPaths {
  std::string cert_file;
  std::string key_file;
};

// Makes a self-signed demo certificate (EC P-256, SAN localhost, 127.0.0.1, ::1; valid
// valid_days, 825 by default, from an hour ago) in dir as cert.pem and key.pem (key mode 0600),
// or reuses the pair already there. Creates dir if needed. Throws std::runtime_error with the
// reason on failure.
CertPaths ensure_self_signed(const std::string& dir, int valid_days = 825);

// What an operator checks of the first certificate in a PEM file.
struct CertificateInfo {
  std::string subject;             // one line, e.g. "CN = paxsense demo, O = paxsense"
  std::int64_t not_after_s = 0;    // end of validity, Unix seconds
  std::string public_key_sha256;   // lowercase hex SHA-256 of the DER SubjectPublicKeyInfo
};
// Throws std::runtime_error when the file cannot be read or holds no PEM certificate.
CertificateInfo certificate_info(const std::string& cert_file);

// certificate_info(cert_file).public_key_sha256: the value to pin in an agent's
// "server_key_sha256".
std::string public_key_sha256_of_pem(const std::string& cert_file);

}  // namespace paxsense::tls
