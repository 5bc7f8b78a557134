#include "common/net/tls.hpp"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <array>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>

using namespace paxsense;
namespace fs = std::filesystem;

namespace {
fs::path temp_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("paxsense-tls-" + tag + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}
// The standard output of a shell command.
std::string run(const std::string& cmd) {
  std::unique_ptr<FILE, int (*)(FILE*)> p(::popen(cmd.c_str(), "r"), ::pclose);
  std::string out;
  std::array<char, 256> buf{};
  while (p && std::fgets(buf.data(), buf.size(), p.get())) out += buf.data();
  return out;
}
}  // namespace

TEST_CASE("certificate_info reads the subject, the end of validity and the key's pin", "[tls]") {
  const fs::path dir = temp_dir("info");
  const auto p = tls::ensure_self_signed(dir.string(), 10);
  const auto info = tls::certificate_info(p.cert_file);
  CHECK(info.subject.find("paxsense demo") != std::string::npos);
  const auto now = static_cast<std::int64_t>(std::time(nullptr));
  CHECK(info.not_after_s > now + 10 * 86400 - 120);
  CHECK(info.not_after_s <= now + 10 * 86400);
  // The pin as openssl's command line computes it: SHA-256 of the DER public key.
  const std::string by_openssl =
      run("openssl x509 -in '" + p.cert_file + "' -pubkey -noout | openssl pkey -pubin -outform der | sha256sum | cut -c1-64");
  REQUIRE(by_openssl.size() >= 64);
  CHECK(info.public_key_sha256 == by_openssl.substr(0, 64));
  CHECK(tls::public_key_sha256_of_pem(p.cert_file) == info.public_key_sha256);
  // The pair is reused, not made again.
  CHECK(tls::certificate_info(tls::ensure_self_signed(dir.string()).cert_file).public_key_sha256 == info.public_key_sha256);
  fs::remove_all(dir);
}

TEST_CASE("certificate_info refuses what is not a certificate", "[tls]") {
  const fs::path dir = temp_dir("bad");
  fs::create_directories(dir);
  CHECK_THROWS_WITH(tls::certificate_info((dir / "missing.pem").string()), Catch::Contains("cannot open"));
  { std::ofstream(dir / "junk.pem") << "not a certificate\n"; }
  CHECK_THROWS_WITH(tls::certificate_info((dir / "junk.pem").string()), Catch::Contains("holds no PEM certificate"));
  fs::remove_all(dir);
}
