#!/usr/bin/env bash
# Builds a libFuzzer target with clang (ASan + UBSan) and runs it.
#   scripts/fuzz.sh [TARGET=summary] [SECONDS=60] [WORKDIR=build/fuzz]
# TARGET: summary (the wire decoder) or request (the server's request path, in memory).
# The corpus of `summary` is seeded with valid summaries from `paxsense summarize` when the CLI
# is built; the generated sources (migrations, car classes) come from the CMake build tree.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET=${1:-summary}
SECS=${2:-60}
W=${3:-build/fuzz}
BUILD=${BUILD_DIR:-build}
CXX=${FUZZ_CXX:-clang++}
command -v "$CXX" >/dev/null || { echo "fuzz: $CXX not found (scripts/setup.sh installs clang)"; exit 1; }
mkdir -p "$W/$TARGET-corpus"
FLAGS=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I. -I/usr/include/eigen3)
COMMON_MIN=(common/summary/codec.cpp common/summary/summary.cpp common/util/crc32.cpp common/util/time.cpp)
case "$TARGET" in
  summary)
    SRC=(tests/fuzz/summary_decode_fuzz.cpp "${COMMON_MIN[@]}"); LIBS=() ;;
  request)
    [ -f "$BUILD/server/proto/gtfs-realtime.pb.cc" ] || { echo "fuzz: build the CMake tree first ($BUILD)"; exit 1; }
    SRC=(tests/fuzz/request_fuzz.cpp server/http/message.cpp server/http/router.cpp server/store/*.cpp server/auth/auth.cpp
         server/api/*.cpp server/feed/*.cpp server/gtfs/*.cpp server/metrics.cpp server/process_stats.cpp server/tls_status.cpp
         server/estimation.cpp server/work_pool.cpp common/net/crypto.cpp
         $(ls common/*/*.cpp | grep -v -e common/net/ -e common/sim/ -e common/daemon/) "$BUILD/server/embedded_migrations.cpp"
         "$BUILD/common/embedded_car_classes.cpp" "$BUILD/server/proto/gtfs-realtime.pb.cc")
    FLAGS+=(-I"$BUILD/server/proto")
    LIBS=(-lsqlite3 -lfftw3 -lcrypto -lprotobuf) ;;
  *) echo "fuzz: unknown target '$TARGET' (summary|request)"; exit 2 ;;
esac
BIN=$W/$TARGET-fuzz
newest=$(ls -t "${SRC[@]}" | head -1)
if [ ! -x "$BIN" ] || [ "$newest" -nt "$BIN" ]; then
  echo "fuzz: building $BIN"
  $CXX "${FLAGS[@]}" "${SRC[@]}" "${LIBS[@]}" -o "$BIN"
fi
if [ "$TARGET" = summary ] && [ -x "$BUILD/tools/paxsense" ] && [ -z "$(ls -A "$W/$TARGET-corpus")" ]; then
  "$BUILD/tools/paxsense" simulate --passengers 30 --length-m 900 --out "$W/seed.csv" >/dev/null
  "$BUILD/tools/paxsense" summarize "$W/seed.csv" --binary "$W/$TARGET-corpus/seed.bin" >/dev/null
fi
ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1} "$BIN" "$W/$TARGET-corpus" -max_total_time="$SECS" -max_len=4096 \
  -print_final_stats=1 -rss_limit_mb=4096 2>&1 | tail -n 12
