// libFuzzer target: the summary decoder (the server's first contact with device bytes) must
// never crash, hang, read out of bounds or leak on any input; what it accepts must re-encode.
// Built and run by scripts/fuzz.sh (clang, -fsanitize=fuzzer,address,undefined).
#include <cstddef>
#include <cstdint>
#include <span>

#include "common/summary/codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::span<const std::uint8_t> in(data, size);
  try {
    const auto batch = paxsense::decode_batch(in, 64);
    for (const auto& s : batch) {
      const auto again = paxsense::encode_summary(s);
      (void)paxsense::decode_summary(std::span<const std::uint8_t>(again));
    }
  } catch (const paxsense::SummaryDecodeError&) {
  }
  return 0;
}
