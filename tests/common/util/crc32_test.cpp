#include "common/util/crc32.hpp"

#include <catch2/catch.hpp>
#include <cstdint>
#include <random>
#include <vector>

namespace {

// CRC-32 from its definition, one bit at a time: the reference the table-driven code must match.
std::uint32_t crc32_bitwise(const unsigned char* p, std::size_t n, std::uint32_t crc = 0) {
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc & 1u) ? 0xEDB88320u ^ (crc >> 1) : crc >> 1;
  }
  return ~crc;
}

}  // namespace

TEST_CASE("crc32 matches the bitwise definition at every length and alignment", "[util][crc32]") {
  std::mt19937 rng(7);
  std::vector<unsigned char> buf(600);
  for (auto& b : buf) b = static_cast<unsigned char>(rng());
  for (std::size_t offset = 0; offset < 8; ++offset)
    for (std::size_t n = 0; n <= 530; n += (n < 40 ? 1 : 37)) {
      INFO("offset " << offset << " length " << n);
      CHECK(paxsense::crc32(buf.data() + offset, n) == crc32_bitwise(buf.data() + offset, n));
    }
  CHECK(paxsense::crc32("123456789", 9) == 0xCBF43926u);
  CHECK(paxsense::crc32(nullptr, 0) == 0u);
}

TEST_CASE("crc32 continues a previous crc as if the bytes were one run", "[util][crc32]") {
  std::mt19937 rng(11);
  std::vector<unsigned char> buf(400);
  for (auto& b : buf) b = static_cast<unsigned char>(rng());
  const std::uint32_t whole = paxsense::crc32(buf.data(), buf.size());
  for (std::size_t cut : {0u, 1u, 7u, 8u, 9u, 100u, 399u, 400u}) {
    INFO("cut at " << cut);
    CHECK(paxsense::crc32(buf.data() + cut, buf.size() - cut, paxsense::crc32(buf.data(), cut)) == whole);
  }
  // A single flipped bit anywhere changes it.
  for (std::size_t i = 0; i < buf.size(); i += 13) {
    auto flipped = buf;
    flipped[i] ^= 0x10;
    CHECK(paxsense::crc32(flipped.data(), flipped.size()) != whole);
  }
}
