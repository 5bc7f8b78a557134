#pragma once
// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), the checksum of zlib and PNG.
// crc32(bytes of "123456789") == 0xCBF43926.

#include <cstddef>
#include <cstdint>

namespace paxsense {

std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc = 0);

}  // namespace paxsense
