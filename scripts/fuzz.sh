#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (AddressSanitizer and UndefinedBehaviorSanitizer on) and
# runs each for RUNS executions (default 1 000 000):
#   - b12_parser_fuzz: the B12 reply/report parser (docs/b12.md, "Fuzzing");
#   - scene_parse_fuzz: the scene parser, every accepted scene loaded into the simulator
#     (docs/scene-format.md, "Fuzzing"); seeded with scenes/ and tests/data/bad_scenes/, run as
#     FUZZ_JOBS parallel jobs (default: the machine's cores) sharing the RUNS between them.
#   scripts/fuzz.sh [RUNS]
# A crash, a sanitizer report or a broken invariant fails the script; the input that did it is
# left in build-fuzz/ (crash-*).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
runs="${1:-1000000}"
jobs="${FUZZ_JOBS:-$(nproc)}"
if ! command -v clang++ >/dev/null 2>&1 || [ ! -d /usr/lib/llvm-14/lib/clang ]; then
  echo "fuzz: installing clang and its runtime"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends clang libclang-rt-14-dev
fi
out="$root/build-fuzz"
mkdir -p "$out/corpus"
cxx=(clang++ -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
     -I"$root")

echo "== fuzz: the B12 reply/report parser, $runs executions =="
"${cxx[@]}" "$root/robot/b12/b12_protocol.cc" "$root/tests/fuzz/b12_parser_fuzz.cc" \
  -o "$out/b12_parser_fuzz"
# Seeds: a status report, query replies, messages, the prompt.
printf '\x03*TW 00001234\r\n%%WDT motors stopped\r\nCLK 0000ABCD\r\nBBS FFFF\r\nBPX 8000\r\nBPY 8000\r\nTPH 0100\r\nTVE 0000\r\nTSF 0000\r\nRVE 0000\r\nRSF 0000\r\n*' \
  > "$out/corpus/seed_report"
(cd "$out" && ./b12_parser_fuzz -runs="$runs" -max_len=512 -print_final_stats=1 corpus)

echo "== fuzz: the scene parser and loader, $runs executions in $jobs jobs =="
# The sim sources a loaded scene needs, with the Debian yaml-cpp, Bullet (double), OSMesa,
# OpenCV and Eigen. Bullet, yaml-cpp and OpenCV are not instrumented: the coverage that guides
# the fuzzer is our parser's and loader's.
"${cxx[@]}" -DBT_USE_DOUBLE_PRECISION -DGL_GLEXT_PROTOTYPES \
  -isystem /usr/include/eigen3 -isystem /usr/include/bullet -isystem /usr/include/opencv4 \
  "$root"/sim/{scene,scene_yaml,scene_geometry,world,occupancy_grid,renderer,floor_texture,camera_mount}.cc \
  "$root"/nav/{calibration,input_file}.cc "$root/tests/fuzz/scene_parse_fuzz.cc" \
  -lyaml-cpp -lBulletDynamics-float64 -lBulletCollision-float64 -lLinearMath-float64 -lOSMesa \
  -lopencv_imgcodecs -lopencv_imgproc -lopencv_core -o "$out/scene_parse_fuzz"
scene_corpus="$out/scene_corpus"
mkdir -p "$scene_corpus"
cp "$root"/scenes/*.yaml "$root"/tests/data/bad_scenes/*.yaml "$scene_corpus/"
per_job=$(( (runs + jobs - 1) / jobs ))
rm -f "$out"/fuzz-*.log
start=$(date +%s)
# A scene input must finish in 10 s (they take milliseconds) and within 2 GB.
(cd "$out" && ./scene_parse_fuzz -runs="$per_job" -jobs="$jobs" -workers="$jobs" -max_len=4096 \
  -timeout=10 -rss_limit_mb=2048 -dict="$root/tests/fuzz/scene_parse_fuzz.dict" \
  -print_final_stats=1 -close_fd_mask=1 "$scene_corpus" >/dev/null 2>&1) ||
  { tail -n 40 "$out"/fuzz-*.log; echo "fuzz: scene_parse_fuzz FAILED"; exit 1; }
for log in "$out"/fuzz-*.log; do
  grep -q "^stat::number_of_executed_units" "$log" ||
    { tail -n 40 "$log"; echo "fuzz: scene_parse_fuzz job did not finish ($log)"; exit 1; }
done
total=$(cat "$out"/fuzz-*.log | sed -n 's/^stat::number_of_executed_units: *//p' |
  awk '{s += $1} END {print s}')
echo "scene_parse_fuzz: $total executions in $jobs jobs, $(( $(date +%s) - start )) s, no crash"
