#!/usr/bin/env bash
# Builds the libFuzzer target of the B12 reply/report parser with clang (AddressSanitizer and
# UndefinedBehaviorSanitizer on) and runs it for RUNS executions (default 1 000 000).
#   scripts/fuzz.sh [RUNS]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
runs="${1:-1000000}"
if ! command -v clang++ >/dev/null 2>&1 || [ ! -d /usr/lib/llvm-14/lib/clang ]; then
  echo "fuzz: installing clang and its runtime"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends clang libclang-rt-14-dev
fi
out="$root/build-fuzz"
mkdir -p "$out/corpus"
clang++ -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -I"$root" "$root/robot/b12_protocol.cc" "$root/tests/fuzz/b12_parser_fuzz.cc" \
  -o "$out/b12_parser_fuzz"
# Seeds: a status report, query replies, messages, the prompt.
printf '\x03*TW 00001234\r\n%%WDT motors stopped\r\nCLK 0000ABCD\r\nBBS FFFF\r\nBPX 8000\r\nBPY 8000\r\nTPH 0100\r\nTVE 0000\r\nTSF 0000\r\nRVE 0000\r\nRSF 0000\r\n*' \
  > "$out/corpus/seed_report"
"$out/b12_parser_fuzz" -runs="$runs" -max_len=512 -print_final_stats=1 "$out/corpus"
