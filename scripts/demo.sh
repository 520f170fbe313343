#!/usr/bin/env bash
# The README's main command: installs what is missing, builds, then runs the default scene
# (scenes/paper_room.yaml) headless — a short scripted drive of the simulated B12 with a rendered
# WAT-902A frame and ground truth after every step, and a sideways stereo pair with its exact
# optical flow — and prints where the results are.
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
"$fbn" simulate "$scene" \
  --script "translate 0.6; rotate -60deg; translate 0.9; rotate 60deg; translate 1.2; rotate 15deg; translate 0.5" \
  --out "$out/drive"
"$fbn" render "$scene" --motion "rotate -90deg; translate 0.05; rotate 90deg" --out "$out/pair"
"$fbn" scene grid "$scene" --resolution 0.02 --out "$out/occupancy.png"

out_abs="$(cd "$out" && pwd)"
cat <<TXT

Done. Results are in $out_abs
  drive/contact_sheet.png   the camera's view after each step of the drive
  drive/topdown.png         the room from above: obstacles, ground-truth (green) and odometry (red) paths
  drive/trajectory.csv      ground-truth and odometry poses over time
  pair/before/image.png     the left image of a 5 cm sideways baseline; pair/after/ the right one
  pair/flow_gt.png          the exact optical flow between them (Middlebury colours; flow_gt.flo)
  occupancy.png             the ground-truth occupancy grid (2 cm cells)
TXT
