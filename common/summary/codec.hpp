#pragma once
// The PSD summary wire format, version 1: compact, little-endian, self-delimiting, checksummed.
// A batch (the body of POST /api/v1/summaries) is summaries concatenated back to back.
// docs/summary-format.md has the same table with worked sizes.
//
//  offset  size  field
//  0       2     magic "PX" (0x50 0x58)
//  2       1     format version (1)
//  3       1     flags: bit 0 = final (else interim); bit 1 = PSD of the cruise only; others 0
//  4       2     total length L of this summary in bytes, checksum included (u16)
//  6       1     device id length D (1–32), then D bytes [A-Za-z0-9._-]
//  7+D     1     car id length C (1–32), then C bytes, same alphabet
//  8+D+C   8     seq (u64)
//  +8      4     ride_seq (u32)
//  +12     8     ride start, UTC ms since epoch (i64)
//  +20     8     ride end, UTC ms (i64), ≥ start
//  +28     4     fs_hz (f32), 1 ≤ fs ≤ 10 000
//  +32     2     nperseg (u16), ≥ 16
//  +34     2     n_avg (u16), Welch segments averaged
//  +36     4     rms of vertical acceleration, m/s² (f32), finite, ≥ 0
//  +40     4     sensor position along the body from its centre, m (f32), |x| ≤ 50
//  +44     2     first bin index (u16)
//  +46     2     bin count N (u16), 1 ≤ N; first + N ≤ nperseg/2 + 1
//  +48     4     log10 PSD of code 0 (f32), PSD in (m/s²)²/Hz
//  +52     4     log10 step per code (f32), 0 < step ≤ 1
//  +56     N     codes (u8): PSD_i = 10^(base + code_i · step)
//  +56+N   4     CRC-32 (IEEE) of bytes 0 … L−5 (u32)
// So L = 68 + D + C + N ≤ kMaxSummaryBytes (512).
//
// Quantisation: step = max(0.01, (log10 max − log10 min)/255), i.e. ≤ 1.16 % relative error per
// bin for a spectrum spanning up to 2.55 decades, and proportionally coarser beyond that. Zero or
// negative PSD values encode as code 0.
//
// Decoding is a security boundary: decode_summary never reads past the given span, never
// allocates more than the declared (bounded) length, and throws SummaryDecodeError with a
// specific code for anything malformed. encode_summary throws std::invalid_argument for a
// summary that cannot be represented (ids, too many bins, out-of-range fields).

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/summary/summary.hpp"

namespace paxsense {

inline constexpr std::size_t kMaxSummaryBytes = 512;
inline constexpr std::uint8_t kSummaryFormatVersion = 1;
inline constexpr const char* kSummaryContentType = "application/vnd.paxsense.summary";

enum class DecodeErrc {
  kTruncated,      // fewer bytes than a header or than the declared length
  kBadMagic,
  kWrongVersion,
  kBadLength,      // declared length inconsistent with the content, or > kMaxSummaryBytes
  kBadChecksum,
  kBadId,
  kOutOfRange,     // a numeric field outside its documented range
  kBadFlags,
};
const char* to_string(DecodeErrc e);

class SummaryDecodeError : public std::runtime_error {
 public:
  SummaryDecodeError(DecodeErrc code, const std::string& what) : std::runtime_error(what), code_(code) {}
  DecodeErrc code() const { return code_; }

 private:
  DecodeErrc code_;
};

std::vector<std::uint8_t> encode_summary(const PsdSummary& s);
// What a load generator changes from one upload of a ride to the next: the device's seq and the
// ride's, and when the ride was.
struct SummaryStamp {
  std::uint64_t seq = 0;
  std::uint32_t ride_seq = 0;
  std::int64_t ride_start_ms = 0, ride_end_ms = 0;
};
// Rewrites those fields of one encoded summary (exactly `wire`, as encode_summary gave it) and
// its checksum, in place: the bytes encode_summary gives for the summary with them, without
// quantising its bins again. Throws SummaryDecodeError if `wire` is not one summary's bytes by
// its header, std::invalid_argument for times the format does not hold (then `wire` is unchanged).
void restamp_summary(std::span<std::uint8_t> wire, const SummaryStamp& stamp);
// Decodes the summary at the start of `bytes`; *consumed (if given) receives its length.
PsdSummary decode_summary(std::span<const std::uint8_t> bytes, std::size_t* consumed = nullptr);
// Decodes a whole batch. Throws on the first bad summary (its index in the message).
std::vector<PsdSummary> decode_batch(std::span<const std::uint8_t> bytes, std::size_t max_count = 1000);

}  // namespace paxsense
