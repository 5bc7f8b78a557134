#include "common/summary/codec.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>

#include "common/util/crc32.hpp"

using namespace paxsense;

namespace {
PsdSummary sample_summary() {
  PsdSummary s;
  s.device_id = "dev-car-101-abc";
  s.car_id = "car-101";
  s.seq = 123456789012ull;
  s.ride_seq = 42;
  s.final = true;
  s.ride_start_ms = 1796000000000;
  s.ride_end_ms = 1796000090500;
  s.fs_hz = 100;
  s.nperseg = 1024;
  s.n_avg = 17;
  s.rms_mps2 = 0.1234;
  s.position_m = 8.75;
  std::vector<double> full(513);
  for (std::size_t k = 0; k < full.size(); ++k) full[k] = 1e-4 * std::exp(-0.01 * static_cast<double>(k)) * (1 + 0.5 * std::sin(0.3 * static_cast<double>(k)));
  set_band(&s, full, kBandLowHz, kBandHighHz);
  return s;
}
std::span<const std::uint8_t> sp(const std::vector<std::uint8_t>& v) { return {v.data(), v.size()}; }
DecodeErrc code_of(const std::vector<std::uint8_t>& v) {
  try {
    decode_summary(sp(v));
  } catch (const SummaryDecodeError& e) {
    return e.code();
  }
  FAIL("decoded");
  return DecodeErrc::kTruncated;
}
void refresh_crc(std::vector<std::uint8_t>& v) {
  const std::uint32_t c = crc32(v.data(), v.size() - 4);
  std::memcpy(v.data() + v.size() - 4, &c, 4);
}
}  // namespace

TEST_CASE("crc32 check value", "[codec]") { CHECK(crc32("123456789", 9) == 0xCBF43926u); }

TEST_CASE("summary round-trips through the wire format within the quantisation", "[codec]") {
  const PsdSummary s = sample_summary();
  CHECK(s.first_bin == 4);          // 0.39 Hz is the first bin at or above 0.3 Hz
  CHECK(s.psd.size() == 304);       // up to 30 Hz
  const auto wire = encode_summary(s);
  CHECK(wire.size() == 68 + s.device_id.size() + s.car_id.size() + s.psd.size());
  CHECK(wire.size() <= kMaxSummaryBytes);
  std::size_t used = 0;
  const PsdSummary d = decode_summary(sp(wire), &used);
  CHECK(used == wire.size());
  CHECK(d.device_id == s.device_id);
  CHECK(d.car_id == s.car_id);
  CHECK(d.seq == s.seq);
  CHECK(d.ride_seq == s.ride_seq);
  CHECK(d.final);
  CHECK(d.ride_start_ms == s.ride_start_ms);
  CHECK(d.ride_end_ms == s.ride_end_ms);
  CHECK(d.fs_hz == 100);
  CHECK(d.nperseg == 1024);
  CHECK(d.n_avg == 17);
  CHECK(d.rms_mps2 == Approx(0.1234).epsilon(1e-6));
  CHECK(d.position_m == Approx(8.75));
  CHECK(d.first_bin == s.first_bin);
  REQUIRE(d.psd.size() == s.psd.size());
  double worst = 0;
  for (std::size_t i = 0; i < s.psd.size(); ++i) worst = std::max(worst, std::fabs(d.psd[i] / s.psd[i] - 1));
  CHECK(worst <= 0.0117);  // half a step of 0.01 in log10
  // JSON form
  nlohmann::json j = d;
  CHECK(j.at("frequency_hz")[0].get<double>() == Approx(4 * 100.0 / 1024));
  PsdSummary back = j.get<PsdSummary>();
  CHECK(back.seq == d.seq);
  CHECK(back.psd == d.psd);
}

TEST_CASE("decoder rejects malformed input with a specific error", "[codec]") {
  const auto good = encode_summary(sample_summary());
  SECTION("truncated") {
    for (std::size_t n : {0ul, 3ul, 6ul, 100ul, good.size() - 1}) {
      std::vector<std::uint8_t> v(good.begin(), good.begin() + static_cast<long>(n));
      const auto c = code_of(v);
      CHECK((c == DecodeErrc::kTruncated || c == DecodeErrc::kBadLength));
    }
  }
  SECTION("bad magic") {
    auto v = good;
    v[0] = 'Q';
    CHECK(code_of(v) == DecodeErrc::kBadMagic);
  }
  SECTION("wrong version") {
    auto v = good;
    v[2] = 2;
    CHECK(code_of(v) == DecodeErrc::kWrongVersion);
  }
  SECTION("unknown flags") {
    auto v = good;
    v[3] |= 0x80;
    CHECK(code_of(v) == DecodeErrc::kBadFlags);
  }
  SECTION("oversized declared length") {
    auto v = good;
    v[4] = 0xFF;
    v[5] = 0x0F;
    CHECK(code_of(v) == DecodeErrc::kBadLength);
  }
  SECTION("bad checksum") {
    auto v = good;
    v[40] ^= 1;
    CHECK(code_of(v) == DecodeErrc::kBadChecksum);
  }
  SECTION("bad id with a valid checksum") {
    auto v = good;
    v[7] = '/';
    refresh_crc(v);
    CHECK(code_of(v) == DecodeErrc::kBadId);
  }
  SECTION("out-of-range fs with a valid checksum") {
    auto v = good;
    const std::size_t off = 8 + 15 + 7 + 28;  // fs_hz
    const float bad = -5.0f;
    std::memcpy(v.data() + off, &bad, 4);
    refresh_crc(v);
    CHECK(code_of(v) == DecodeErrc::kOutOfRange);
  }
  SECTION("bin count inconsistent with the length") {
    auto v = good;
    const std::size_t off = 8 + 15 + 7 + 46;  // bin count
    v[off] = static_cast<std::uint8_t>(v[off] - 1);
    refresh_crc(v);
    CHECK(code_of(v) == DecodeErrc::kBadLength);
  }
}

TEST_CASE("batches decode back to back and stop at the first bad summary", "[codec]") {
  std::vector<std::uint8_t> batch;
  for (int i = 0; i < 5; ++i) {
    PsdSummary s = sample_summary();
    s.seq = static_cast<std::uint64_t>(100 + i);
    const auto w = encode_summary(s);
    batch.insert(batch.end(), w.begin(), w.end());
  }
  const auto all = decode_batch(sp(batch));
  REQUIRE(all.size() == 5);
  CHECK(all[4].seq == 104);
  CHECK_THROWS_AS(decode_batch(sp(batch), 4), SummaryDecodeError);
  batch.push_back(0x50);
  CHECK_THROWS_AS(decode_batch(sp(batch)), SummaryDecodeError);
}

TEST_CASE("encoder refuses what the format cannot hold", "[codec]") {
  PsdSummary s = sample_summary();
  s.car_id = "has space";
  CHECK_THROWS_AS(encode_summary(s), std::invalid_argument);
  s = sample_summary();
  s.psd.assign(460, 1e-3);
  s.first_bin = 0;
  CHECK_THROWS_AS(encode_summary(s), std::invalid_argument);  // > 512 bytes
}

TEST_CASE("a restamped summary is the encoding of the summary with the new seqs and times", "[codec]") {
  const PsdSummary s = sample_summary();
  std::vector<std::uint8_t> wire = encode_summary(s);
  const SummaryStamp stamps[] = {{7, 7, 1796000000000, 1796000090000},
                                 {0xFFFFFFFFFFFFFFFFull, 0xFFFFFFFFu, 946684800000, 4102444800000},
                                 {1, 0, 1800000000000, 1800000000000}};
  for (const SummaryStamp& st : stamps) {
    restamp_summary(wire, st);
    PsdSummary t = s;
    t.seq = st.seq, t.ride_seq = st.ride_seq, t.ride_start_ms = st.ride_start_ms, t.ride_end_ms = st.ride_end_ms;
    CHECK(wire == encode_summary(t));
    const PsdSummary d = decode_summary(sp(wire));
    CHECK(d.seq == st.seq);
    CHECK(d.ride_seq == st.ride_seq);
    CHECK(d.ride_start_ms == st.ride_start_ms);
    CHECK(d.ride_end_ms == st.ride_end_ms);
  }
  // Times the format does not hold: refused, the bytes left as they were.
  const std::vector<std::uint8_t> before = wire;
  CHECK_THROWS_AS(restamp_summary(wire, {9, 9, 1796000090000, 1796000000000}), std::invalid_argument);  // ends before it starts
  CHECK_THROWS_AS(restamp_summary(wire, {9, 9, 946684799999, 1796000000000}), std::invalid_argument);   // before 2000
  CHECK_THROWS_AS(restamp_summary(wire, {9, 9, 1796000000000, 4102444800001}), std::invalid_argument);  // after 2100
  CHECK(wire == before);
  // Not one whole summary: refused.
  const SummaryStamp ok{9, 9, 1796000000000, 1796000090000};
  std::vector<std::uint8_t> longer = wire;
  longer.push_back(0);
  CHECK_THROWS_AS(restamp_summary(longer, ok), SummaryDecodeError);
  CHECK(std::equal(wire.begin(), wire.end(), longer.begin()));
  std::vector<std::uint8_t> shorter(wire.begin(), wire.end() - 1);
  CHECK_THROWS_AS(restamp_summary(shorter, ok), SummaryDecodeError);
  std::vector<std::uint8_t> bad_magic = wire;
  bad_magic[0] = 'Q';
  CHECK_THROWS_AS(restamp_summary(bad_magic, ok), SummaryDecodeError);
  std::vector<std::uint8_t> long_ids = wire;
  long_ids[6] = 255, long_ids[7 + 255] = 255;  // ids that leave no room for the fields after them
  CHECK_THROWS_AS(restamp_summary(long_ids, ok), SummaryDecodeError);
}

TEST_CASE("random bytes never crash the decoder", "[codec]") {
  std::mt19937_64 rng(99);
  const auto good = encode_summary(sample_summary());
  int rejected = 0;
  for (int i = 0; i < 20000; ++i) {
    auto v = good;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int k = 0; k < flips; ++k) v[rng() % v.size()] = static_cast<std::uint8_t>(rng());
    if (rng() % 4 == 0) v.resize(rng() % (v.size() + 1));
    try {
      decode_summary(sp(v));
    } catch (const SummaryDecodeError&) {
      ++rejected;
    }
  }
  CHECK(rejected > 19000);  // corrupted copies fail the checksum or a check
}
