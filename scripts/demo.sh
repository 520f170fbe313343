#!/usr/bin/env bash
# The README's main command: installs what is missing, builds, then runs the paper's experiment
# headless — the FBN cycle with the dynamic field planner driving the simulated B12 through
# scenes/paper_room.yaml to its goal — and prints where the report is.
#   scripts/demo.sh [OUT_DIR]     (default: out/demo)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
out="${1:-$root/out/demo}"

scripts/deps.sh
FBN_BUILD_DIR="$root/build" scripts/build.sh
fbn="$root/build/robot/fbn"
scene="$root/scenes/paper_room.yaml"

"$fbn" scene check "$root"/scenes/*.yaml
"$fbn" run "$scene" --planner df --out "$out/run"

out_abs="$(cd "$out" && pwd)"
cat <<TXT

Done. Results are in $out_abs/run
  report.html               open this: outcome, metrics, the top-down maps and every cycle's panels
  topdown.png               the room from above: obstacles, ground-truth (green), odometry (red)
                            and planned waypoints (orange)
  enclosure.png             the enclosure memory at the end, which judges "no path" (obstacle
                            cells no true obstacle supports in orange)
  cycles/NN/panels.png      the paper's eight panels of cycle NN (left, right, flow, depth,
                            obstacles, RCM, dynamic field, motion path); each also as its own PNG
  metrics.json              success, collisions, bumps, path and optimal length, per-stage times,
                            flow EPE, depth error, obstacle precision/recall per cycle
TXT
