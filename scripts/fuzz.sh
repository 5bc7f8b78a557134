#!/usr/bin/env bash
# Builds the libFuzzer target for the summary decoder with clang and runs it.
#   scripts/fuzz.sh [SECONDS=60] [WORKDIR=build/fuzz]
# Seeds the corpus with valid summaries made by `paxsense summarize` when the CLI is built.
set -euo pipefail
cd "$(dirname "$0")/.."
SECS=${1:-60}
W=${2:-build/fuzz}
mkdir -p "$W/corpus"
CXX=${FUZZ_CXX:-clang++}
command -v "$CXX" >/dev/null || { echo "fuzz: $CXX not found (scripts/setup.sh installs clang)"; exit 1; }
if [ ! -x "$W/summary_decode_fuzz" ] || [ tests/fuzz/summary_decode_fuzz.cpp -nt "$W/summary_decode_fuzz" ] \
   || [ common/summary/codec.cpp -nt "$W/summary_decode_fuzz" ]; then
  $CXX -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I. \
    tests/fuzz/summary_decode_fuzz.cpp common/summary/codec.cpp common/summary/summary.cpp common/util/crc32.cpp \
    common/util/time.cpp -o "$W/summary_decode_fuzz"
fi
if [ -x build/tools/paxsense ] && [ -z "$(ls -A "$W/corpus")" ]; then
  build/tools/paxsense simulate --passengers 30 --length-m 900 --out "$W/seed.csv" >/dev/null
  build/tools/paxsense summarize "$W/seed.csv" --binary "$W/corpus/seed.bin" >/dev/null
fi
"$W/summary_decode_fuzz" "$W/corpus" -max_total_time="$SECS" -max_len=4096 -print_final_stats=1 2>&1 | tail -n 12
