#include "common/net/tls.hpp"

#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "common/net/crypto.hpp"

namespace paxsense::tls {
namespace {

template <typename T, void (*F)(T*)>
struct Deleter {
  void operator()(T* p) const { F(p); }
};
using PkeyPtr = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using X509Ptr = std::unique_ptr<X509, Deleter<X509, X509_free>>;

void fail(const std::string& what) { throw std::runtime_error("self-signed certificate: " + what); }

}  // namespace

CertPaths ensure_self_signed(const std::string& dir, int valid_days) {
  namespace fs = std::filesystem;
  CertPaths p{(fs::path(dir) / "cert.pem").string(), (fs::path(dir) / "key.pem").string()};
  std::error_code ec;
  if (fs::exists(p.cert_file, ec) && fs::exists(p.key_file, ec)) return p;
  fs::create_directories(dir, ec);
  if (ec) fail("cannot create directory '" + dir + "': " + ec.message());

  PkeyPtr key(EVP_EC_gen("P-256"));
  if (!key) fail("key generation failed");
  X509Ptr x(X509_new());
  X509_set_version(x.get(), 2);
  ASN1_INTEGER_set(X509_get_serialNumber(x.get()), static_cast<long>(std::hash<std::string>{}(crypto::random_token(8)) & 0x7fffffff));
  X509_gmtime_adj(X509_getm_notBefore(x.get()), -3600);
  X509_gmtime_adj(X509_getm_notAfter(x.get()), static_cast<long>(valid_days) * 24 * 3600);
  X509_set_pubkey(x.get(), key.get());
  X509_NAME* name = X509_get_subject_name(x.get());
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC, reinterpret_cast<const unsigned char*>("paxsense demo"), -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_ASC, reinterpret_cast<const unsigned char*>("paxsense"), -1, -1, 0);
  X509_set_issuer_name(x.get(), name);
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, x.get(), x.get(), nullptr, nullptr, 0);
  const char* exts[][2] = {{"subjectAltName", "DNS:localhost,IP:127.0.0.1,IP:0:0:0:0:0:0:0:1"},
                           {"basicConstraints", "critical,CA:TRUE"},
                           {"keyUsage", "critical,digitalSignature,keyCertSign"},
                           {"extendedKeyUsage", "serverAuth"},
                           // Key identifiers (RFC 5280 asks them of a CA certificate): a client's CA
                           // bundle holding two of these certificates, whose names are the same
                           // (the old and a renewed one), finds the right one by them.
                           {"subjectKeyIdentifier", "hash"},
                           {"authorityKeyIdentifier", "keyid:always"}};
  for (auto& e : exts) {
    X509_EXTENSION* ext = X509V3_EXT_conf(nullptr, &ctx, e[0], e[1]);
    if (!ext) fail(std::string("extension ") + e[0]);
    X509_add_ext(x.get(), ext, -1);
    X509_EXTENSION_free(ext);
  }
  if (!X509_sign(x.get(), key.get(), EVP_sha256())) fail("signing failed");

  const std::string tmp_key = p.key_file + ".tmp", tmp_cert = p.cert_file + ".tmp";
  {
    mode_t old = umask(077);
    FILE* f = std::fopen(tmp_key.c_str(), "w");
    umask(old);
    if (!f) fail("cannot write '" + tmp_key + "'");
    const bool ok = PEM_write_PrivateKey(f, key.get(), nullptr, nullptr, 0, nullptr, nullptr) == 1;
    std::fclose(f);
    if (!ok) fail("cannot write key");
    chmod(tmp_key.c_str(), 0600);
  }
  {
    FILE* f = std::fopen(tmp_cert.c_str(), "w");
    if (!f) fail("cannot write '" + tmp_cert + "'");
    const bool ok = PEM_write_X509(f, x.get()) == 1;
    std::fclose(f);
    if (!ok) fail("cannot write certificate");
  }
  fs::rename(tmp_key, p.key_file, ec);
  if (!ec) fs::rename(tmp_cert, p.cert_file, ec);
  if (ec) fail("cannot install files: " + ec.message());
  return p;
}

CertificateInfo certificate_info(const std::string& cert_file) {
  FILE* f = std::fopen(cert_file.c_str(), "r");
  if (!f) throw std::runtime_error("cannot open certificate '" + cert_file + "'");
  X509Ptr x(PEM_read_X509(f, nullptr, nullptr, nullptr));
  std::fclose(f);
  if (!x) throw std::runtime_error("'" + cert_file + "' holds no PEM certificate");
  CertificateInfo info;
  char line[512];
  BIO* bio = BIO_new(BIO_s_mem());
  if (bio && X509_NAME_print_ex(bio, X509_get_subject_name(x.get()), 0, XN_FLAG_ONELINE & ~ASN1_STRFLGS_ESC_MSB) >= 0) {
    const int n = BIO_read(bio, line, sizeof line - 1);
    if (n > 0) info.subject.assign(line, static_cast<std::size_t>(n));
  }
  BIO_free(bio);
  // notAfter as Unix seconds: its distance from the epoch.
  ASN1_TIME* epoch = ASN1_TIME_set(nullptr, 0);
  int days = 0, secs = 0;
  const bool diff_ok = epoch && ASN1_TIME_diff(&days, &secs, epoch, X509_get0_notAfter(x.get())) == 1;
  ASN1_TIME_free(epoch);
  if (!diff_ok) throw std::runtime_error("'" + cert_file + "': unreadable notAfter time");
  info.not_after_s = static_cast<std::int64_t>(days) * 86400 + secs;
  unsigned char* der = nullptr;
  const int n = i2d_PUBKEY(X509_get0_pubkey(x.get()), &der);
  if (n <= 0) throw std::runtime_error("'" + cert_file + "': cannot encode public key");
  info.public_key_sha256 = crypto::sha256_hex(std::string_view(reinterpret_cast<char*>(der), static_cast<std::size_t>(n)));
  OPENSSL_free(der);
  return info;
}

std::string public_key_sha256_of_pem(const std::string& cert_file) { return certificate_info(cert_file).public_key_sha256; }

}  // namespace paxsense::tls
