#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (AddressSanitizer and UndefinedBehaviorSanitizer on) and
# runs each for RUNS executions (default 1 000 000):
#   - b12_parser_fuzz: the B12 reply/report parser (docs/b12.md, "Fuzzing");
#   - scene_parse_fuzz: the scene parser, every accepted scene loaded into the simulator
#     (docs/scene-format.md, "Fuzzing"); seeded with scenes/ and tests/data/bad_scenes/, run as
#     FUZZ_JOBS parallel jobs (default: the machine's cores) sharing the RUNS between them.
#   - link_message_fuzz: the link message decoder (docs/remote.md, "Fuzzing"); seeded with one
#     message of each kind, written by protoc from text.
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

echo "== fuzz: the link message decoder, $runs executions =="
# The decoding sources and the protobuf code protoc generates from robot/remote/fbn_link.proto,
# with the Debian protobuf and OpenCV (not instrumented: the coverage is our decoder's).
link_gen="$out/link_gen"
mkdir -p "$link_gen"
protoc -I"$root" --cpp_out="$link_gen" "$root/robot/remote/fbn_link.proto"
"${cxx[@]}" -isystem "$link_gen" -isystem /usr/include/eigen3 -isystem /usr/include/opencv4 \
  "$root/robot/remote/link_codec.cc" "$link_gen/robot/remote/fbn_link.pb.cc" \
  "$root/nav/calibration.cc" "$root/robot/hal/hal.cc" "$root/tests/fuzz/link_message_fuzz.cc" \
  -lprotobuf -lopencv_core -pthread -o "$out/link_message_fuzz"
# Seeds: one envelope of each kind, from protobuf text format.
link_corpus="$out/link_corpus"
mkdir -p "$link_corpus"
link_seed() {
  printf '%s\n' "$2" | protoc -I"$root" --encode=fbn.link.Envelope \
    "$root/robot/remote/fbn_link.proto" > "$link_corpus/$1"
}
link_seed hello 'protocol_version: 1 request_id: 1 session_id: 7 hello { role: ROLE_ROBOT }'
link_seed hello_reply 'protocol_version: 1 request_id: 1 hello_reply { role: ROLE_CAMERA
  clock: HAL_CLOCK_SIMULATED camera { width_px: 4 height_px: 2 alpha_x_px: 2.25 alpha_y_px: 2.25
  c_x_px: 1.5 c_y_px: 0.5 } }'
link_seed frame 'protocol_version: 1 request_id: 2 frame { status { } timestamp_s: 0.5
  width_px: 4 height_px: 2 model { width_px: 4 height_px: 2 alpha_x_px: 2.25 alpha_y_px: 2.25
  c_x_px: 1.5 c_y_px: 0.5 } sequence: 3 image: "abcdefgh" }'
link_seed command 'protocol_version: 1 request_id: 3 robot_command { translate { distance_m: 0.5 } }'
link_seed wait_slice 'protocol_version: 1 request_id: 4 robot_command { wait_slice { max_duration_s: 2 } }'
link_seed robot_reply 'protocol_version: 1 request_id: 4 robot_reply { status { } wait { result {
  outcome: MOTION_OUTCOME_BUMPED bump { index: 1 name: "front_left" time_s: 1.5 } status { }
  end_time_s: 1.5 } start_time_s: 1.25 at_rest: true } state { odometry { x_m: 0.25 }
  bump_mask: 2 health { connected: true detail: "simulated B12" } } }'
link_seed error 'protocol_version: 1 request_id: 5 error_reply { error: HAL_ERROR_DISCONNECTED message: "not attached" }'
link_seed cycle 'protocol_version: 1 cycle_status { cycle_index: 2 kind: "planned" odometry { }
  outcome: "running" goal { x_m: 2.5 } panels { name: "flow" png: "\211PNG\r\n\032\nIHDR" } }'
link_seed version2 'protocol_version: 2 request_id: 6 heartbeat { }'
link_seed sim_truth_query 'protocol_version: 1 request_id: 7 session_id: 9 sim_truth_query { }'
link_seed sim_truth_reply 'protocol_version: 1 request_id: 7 sim_truth_reply { pose { x_m: -0.5
  y_m: 0.5 yaw_rad: 0.3 } time_s: 2.375 obstacles { x_m: 1 y_m: -0.25 z_m: 0.2 qw: 1 }
  obstacles { x_m: -2 y_m: 1.5 z_m: 0.05 qw: 0.7071067811865476 qz: 0.7071067811865476 } }'
(cd "$out" && ./link_message_fuzz -runs="$runs" -max_len=4096 -print_final_stats=1 "$link_corpus")
