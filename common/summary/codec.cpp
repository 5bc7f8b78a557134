#include "common/summary/codec.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "common/util/crc32.hpp"

namespace paxsense {
namespace {

static_assert(std::endian::native == std::endian::little, "wire format code assumes a little-endian host");

constexpr std::size_t kFixedBytes = 68;  // everything but the two ids and the codes
constexpr std::int64_t kEarliestMs = 946684800000LL, kLatestMs = 4102444800000LL;  // 2000-01-01, 2100-01-01 UTC
constexpr double kMinStep = 0.01;

class Writer {
 public:
  template <typename T>
  void put(T v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    out.insert(out.end(), b, b + sizeof(T));
  }
  void put_id(const std::string& id) {
    put(static_cast<std::uint8_t>(id.size()));
    out.insert(out.end(), id.begin(), id.end());
  }
  std::vector<std::uint8_t> out;
};

class Reader {
 public:
  Reader(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  template <typename T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, p_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string get_id(const char* what) {
    auto len = get<std::uint8_t>();
    if (len == 0 || len > 32) throw SummaryDecodeError(DecodeErrc::kBadId, std::string(what) + " length out of range");
    need(len);
    std::string s(reinterpret_cast<const char*>(p_ + pos_), len);
    pos_ += len;
    if (!valid_id(s)) throw SummaryDecodeError(DecodeErrc::kBadId, std::string(what) + " has characters outside [A-Za-z0-9._-]");
    return s;
  }
  const std::uint8_t* here() const { return p_ + pos_; }
  void skip(std::size_t k) {
    need(k);
    pos_ += k;
  }
  std::size_t pos() const { return pos_; }

 private:
  void need(std::size_t k) const {
    if (n_ - pos_ < k) throw SummaryDecodeError(DecodeErrc::kBadLength, "fields run past the declared length");
  }
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_ = 0;
};

void check(bool ok, const char* what) {
  if (!ok) throw SummaryDecodeError(DecodeErrc::kOutOfRange, what);
}

bool finite_f32(double v) { return std::isfinite(v) && std::fabs(v) < 3.0e38; }

}  // namespace

const char* to_string(DecodeErrc e) {
  switch (e) {
    case DecodeErrc::kTruncated: return "truncated";
    case DecodeErrc::kBadMagic: return "bad_magic";
    case DecodeErrc::kWrongVersion: return "wrong_version";
    case DecodeErrc::kBadLength: return "bad_length";
    case DecodeErrc::kBadChecksum: return "bad_checksum";
    case DecodeErrc::kBadId: return "bad_id";
    case DecodeErrc::kOutOfRange: return "out_of_range";
    case DecodeErrc::kBadFlags: return "bad_flags";
  }
  return "unknown";
}

std::vector<std::uint8_t> encode_summary(const PsdSummary& s) {
  auto bad = [](const std::string& w) { throw std::invalid_argument("encode_summary: " + w); };
  if (!valid_id(s.device_id)) bad("device_id must be 1-32 chars of [A-Za-z0-9._-]");
  if (!valid_id(s.car_id)) bad("car_id must be 1-32 chars of [A-Za-z0-9._-]");
  if (s.psd.empty()) bad("empty spectrum");
  const std::size_t total = kFixedBytes + s.device_id.size() + s.car_id.size() + s.psd.size();
  if (total > kMaxSummaryBytes)
    bad("summary would be " + std::to_string(total) + " bytes (max " + std::to_string(kMaxSummaryBytes) +
        "); narrow the band or lower nperseg");
  if (!(s.fs_hz >= 1.0 && s.fs_hz <= 10000.0)) bad("fs_hz out of range");
  if (s.nperseg < 16 || s.nperseg > 65535) bad("nperseg out of range");
  if (s.n_avg > 65535) bad("n_avg out of range");
  if (s.first_bin + s.psd.size() > s.nperseg / 2 + 1) bad("bins beyond Nyquist");
  if (s.ride_end_ms < s.ride_start_ms) bad("ride ends before it starts");
  if (!(std::isfinite(s.rms_mps2) && s.rms_mps2 >= 0)) bad("rms must be finite and >= 0");
  if (!(std::isfinite(s.position_m) && std::fabs(s.position_m) <= 50)) bad("position_m out of range");

  double lo = INFINITY, hi = -INFINITY;
  for (double p : s.psd) {
    if (!std::isfinite(p)) bad("non-finite PSD value");
    if (p > 0) {
      lo = std::min(lo, std::log10(p));
      hi = std::max(hi, std::log10(p));
    }
  }
  if (!std::isfinite(lo)) lo = hi = -30.0;  // all zero
  const double step = std::max(kMinStep, (hi - lo) / 255.0);
  const auto base = static_cast<float>(lo);
  const auto fstep = static_cast<float>(step);

  Writer w;
  w.out.reserve(total);
  w.put<std::uint8_t>('P');
  w.put<std::uint8_t>('X');
  w.put<std::uint8_t>(kSummaryFormatVersion);
  w.put<std::uint8_t>(static_cast<std::uint8_t>((s.final ? 1 : 0) | (s.cruise_only ? 2 : 0)));
  w.put<std::uint16_t>(static_cast<std::uint16_t>(total));
  w.put_id(s.device_id);
  w.put_id(s.car_id);
  w.put<std::uint64_t>(s.seq);
  w.put<std::uint32_t>(s.ride_seq);
  w.put<std::int64_t>(s.ride_start_ms);
  w.put<std::int64_t>(s.ride_end_ms);
  w.put<float>(static_cast<float>(s.fs_hz));
  w.put<std::uint16_t>(static_cast<std::uint16_t>(s.nperseg));
  w.put<std::uint16_t>(static_cast<std::uint16_t>(s.n_avg));
  w.put<float>(static_cast<float>(s.rms_mps2));
  w.put<float>(static_cast<float>(s.position_m));
  w.put<std::uint16_t>(static_cast<std::uint16_t>(s.first_bin));
  w.put<std::uint16_t>(static_cast<std::uint16_t>(s.psd.size()));
  w.put<float>(base);
  w.put<float>(fstep);
  for (double p : s.psd) {
    double code = p > 0 ? std::round((std::log10(p) - base) / fstep) : 0.0;
    w.put<std::uint8_t>(static_cast<std::uint8_t>(std::clamp(code, 0.0, 255.0)));
  }
  w.put<std::uint32_t>(crc32(w.out.data(), w.out.size()));
  return std::move(w.out);
}

void restamp_summary(std::span<std::uint8_t> wire, const SummaryStamp& stamp) {
  if (wire.size() < kFixedBytes + 2 || wire[0] != 'P' || wire[1] != 'X' || wire[2] != kSummaryFormatVersion)
    throw SummaryDecodeError(DecodeErrc::kBadMagic, "restamp: not a paxsense summary");
  const std::size_t len = static_cast<std::size_t>(wire[4]) | (static_cast<std::size_t>(wire[5]) << 8);
  if (len != wire.size()) throw SummaryDecodeError(DecodeErrc::kBadLength, "restamp: declared length " + std::to_string(len) + ", have " +
                                                                               std::to_string(wire.size()) + " bytes");
  const std::size_t d = wire[6];
  if (7 + d >= len) throw SummaryDecodeError(DecodeErrc::kBadId, "restamp: device id past the end");
  const std::size_t at = 8 + d + wire[7 + d];  // seq, ride_seq, ride start, ride end
  if (at + 60 > len) throw SummaryDecodeError(DecodeErrc::kBadLength, "restamp: ids leave no room for the fixed fields");
  if (!(stamp.ride_start_ms >= kEarliestMs && stamp.ride_start_ms <= kLatestMs && stamp.ride_end_ms >= stamp.ride_start_ms &&
        stamp.ride_end_ms <= kLatestMs))
    throw std::invalid_argument("restamp: ride times outside 2000-2100 or ending before they start");
  std::memcpy(wire.data() + at, &stamp.seq, 8);
  std::memcpy(wire.data() + at + 8, &stamp.ride_seq, 4);
  std::memcpy(wire.data() + at + 12, &stamp.ride_start_ms, 8);
  std::memcpy(wire.data() + at + 20, &stamp.ride_end_ms, 8);
  const std::uint32_t crc = crc32(wire.data(), len - 4);
  std::memcpy(wire.data() + len - 4, &crc, 4);
}

PsdSummary decode_summary(std::span<const std::uint8_t> bytes, std::size_t* consumed) {
  if (bytes.size() < 6) throw SummaryDecodeError(DecodeErrc::kTruncated, "shorter than a summary header");
  if (bytes[0] != 'P' || bytes[1] != 'X') throw SummaryDecodeError(DecodeErrc::kBadMagic, "not a paxsense summary (magic)");
  if (bytes[2] != kSummaryFormatVersion)
    throw SummaryDecodeError(DecodeErrc::kWrongVersion, "unsupported format version " + std::to_string(bytes[2]));
  if (bytes[3] & ~3u) throw SummaryDecodeError(DecodeErrc::kBadFlags, "unknown flag bits set");
  const std::size_t len = static_cast<std::size_t>(bytes[4]) | (static_cast<std::size_t>(bytes[5]) << 8);
  if (len > kMaxSummaryBytes || len < kFixedBytes + 2)
    throw SummaryDecodeError(DecodeErrc::kBadLength, "declared length " + std::to_string(len) + " out of range");
  if (bytes.size() < len)
    throw SummaryDecodeError(DecodeErrc::kTruncated, "declared " + std::to_string(len) + " bytes, have " + std::to_string(bytes.size()));
  std::uint32_t want;
  std::memcpy(&want, bytes.data() + len - 4, 4);
  if (crc32(bytes.data(), len - 4) != want) throw SummaryDecodeError(DecodeErrc::kBadChecksum, "checksum mismatch");

  Reader r(bytes.data(), len - 4);
  r.skip(6);
  PsdSummary s;
  s.version = kSummaryFormatVersion;
  s.final = (bytes[3] & 1u) != 0;
  s.cruise_only = (bytes[3] & 2u) != 0;
  s.device_id = r.get_id("device id");
  s.car_id = r.get_id("car id");
  s.seq = r.get<std::uint64_t>();
  s.ride_seq = r.get<std::uint32_t>();
  s.ride_start_ms = r.get<std::int64_t>();
  s.ride_end_ms = r.get<std::int64_t>();
  s.fs_hz = r.get<float>();
  s.nperseg = r.get<std::uint16_t>();
  s.n_avg = r.get<std::uint16_t>();
  s.rms_mps2 = r.get<float>();
  s.position_m = r.get<float>();
  s.first_bin = r.get<std::uint16_t>();
  const std::size_t n = r.get<std::uint16_t>();
  const double base = r.get<float>();
  const double step = r.get<float>();
  // Times: 2000-01-01 .. 2100-01-01.
  check(s.ride_start_ms >= kEarliestMs && s.ride_start_ms <= kLatestMs, "ride start outside 2000-2100");
  check(s.ride_end_ms >= s.ride_start_ms && s.ride_end_ms <= kLatestMs, "ride end before start or after 2100");
  check(s.fs_hz >= 1.0 && s.fs_hz <= 10000.0, "fs_hz outside 1-10000");
  check(s.nperseg >= 16, "nperseg below 16");
  check(std::isfinite(s.rms_mps2) && s.rms_mps2 >= 0, "rms not finite or negative");
  check(std::isfinite(s.position_m) && std::fabs(s.position_m) <= 50, "position outside +-50 m");
  check(n >= 1, "no bins");
  check(s.first_bin + n <= s.nperseg / 2 + 1, "bins beyond Nyquist");
  check(finite_f32(base) && base > -60 && base < 30, "log10 base out of range");
  check(std::isfinite(step) && step > 0 && step <= 1, "log10 step out of range");
  if (r.pos() + n != len - 4) throw SummaryDecodeError(DecodeErrc::kBadLength, "declared length does not match the bin count");
  const std::uint8_t* codes = r.here();
  // The values of the codes the summary uses, lowest to highest, from one pow and then a product
  // per code (10^(base + (c+1)·step) = 10^(base + c·step)·10^step; a relative error of about
  // 2e-16 per code, at most 6e-14, where a code's step is at least 2.3 %), not a pow per bin.
  std::uint8_t lo = 255, hi = 0;
  for (std::size_t i = 0; i < n; ++i) lo = std::min(lo, codes[i]), hi = std::max(hi, codes[i]);
  double value[256];
  value[lo] = std::pow(10.0, base + lo * step);
  const double ratio = std::pow(10.0, step);
  for (int c = lo + 1; c <= hi; ++c) value[c] = value[c - 1] * ratio;
  s.psd.reserve(n);  // (not resized first: zeroing the bins before writing them was half the loop's cost)
  for (std::size_t i = 0; i < n; ++i) s.psd.push_back(value[codes[i]]);
  if (consumed) *consumed = len;
  return s;
}

std::vector<PsdSummary> decode_batch(std::span<const std::uint8_t> bytes, std::size_t max_count) {
  std::vector<PsdSummary> out;
  std::size_t off = 0;
  while (off < bytes.size()) {
    if (out.size() >= max_count)
      throw SummaryDecodeError(DecodeErrc::kBadLength, "batch holds more than " + std::to_string(max_count) + " summaries");
    std::size_t used = 0;
    try {
      out.push_back(decode_summary(bytes.subspan(off), &used));
    } catch (const SummaryDecodeError& e) {
      throw SummaryDecodeError(e.code(), "summary " + std::to_string(out.size()) + ": " + e.what());
    }
    off += used;
  }
  return out;
}

}  // namespace paxsense
