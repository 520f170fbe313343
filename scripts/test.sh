#!/usr/bin/env bash
# The README's test command: installs what is missing, builds with warnings as errors, runs every
# test (unit tests, the promise tests, the dependency rule, one smoke run of each benchmark),
# fuzzes the B12 parser, the scene parser and the link messages (scripts/fuzz.sh), then builds
# again with AddressSanitizer + UndefinedBehaviorSanitizer and runs the unit tests there.
#   FBN_SKIP_SANITIZERS=1 scripts/test.sh   skips the sanitizer build (quicker local runs)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
jobs="$(nproc)"

scripts/deps.sh

echo "== build (Release, -Werror) =="
FBN_BUILD_DIR="$root/build" scripts/build.sh
echo "== tests =="
ctest --test-dir "$root/build" --output-on-failure -j "$jobs" --timeout 600

echo "== fuzz: the B12 reply/report parser, the scene parser and loader, the link messages, 1 000 000 executions each (libFuzzer, clang) =="
mkdir -p "$root/build-fuzz"
if ! scripts/fuzz.sh 1000000 > "$root/build-fuzz/fuzz.log" 2>&1; then
  tail -n 60 "$root/build-fuzz/fuzz.log"
  echo "fuzz: FAILED (log: build-fuzz/fuzz.log)"
  exit 1
fi
grep -E "^(== fuzz|Done [0-9]+ runs|scene_parse_fuzz: )" "$root/build-fuzz/fuzz.log"

if [ "${FBN_SKIP_SANITIZERS:-0}" = "1" ]; then
  echo "== sanitizer build skipped (FBN_SKIP_SANITIZERS=1) =="
  exit 0
fi

echo "== build (ASan + UBSan) =="
# -O1 with line tables only: the level the sanitizers are made for, and half the compile time
# of -O2 -g (measured: 23 s against 43 s for robot/eval/scene_run.cc), which keeps CI under 30 min.
FBN_BUILD_DIR="$root/build-asan" scripts/build.sh -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" -DFBN_SANITIZE=ON -DFBN_BUILD_BENCHMARKS=OFF
echo "== unit tests under ASan + UBSan =="
# Mesa's llvmpipe keeps a few process-lifetime allocations; tests/lsan.supp names them.
ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1" \
LSAN_OPTIONS="suppressions=$root/tests/lsan.supp:print_suppressions=0" \
UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
  ctest --test-dir "$root/build-asan" -L unit --output-on-failure -j "$jobs" --timeout 900
