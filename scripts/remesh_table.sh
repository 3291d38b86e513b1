#!/bin/bash
# Regenerates the results table of docs/remesh.md: `srwave remesh` with default options on six
# CGAL samples, plus armadillo to 5 levels. Usage: scripts/remesh_table.sh [BUILD_DIR] [THREADS]
set -euo pipefail
build=${1:-build}
threads=${2:-2}
meshes="$build/data-cache/data/meshes"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
row() {  # name, extra args...
  local name=$1; shift
  "$build/srwave" remesh "$meshes/$name.off" -o "$out/$name.ply" --json --threads "$threads" "$@" \
    > "$out/$name.json"
  python3 - "$out/$name.json" "$name ${*:-}" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); s = j["seconds"]; e = j["error"]
print(f"| {sys.argv[2].strip()} | {j['input']['vertices']} | {j['base']['vertices']} | {j['levels']} "
      f"| {j['sr_vertices']} | {e['psnr_db']:.2f} | {100*e['hausdorff_relative']:.3f} "
      f"| {100*j['normal_share']:.2f} | {j['sr_angles']['min_degrees']:.2f} "
      f"| {j['flipped_faces']} | {j['degenerate_faces']} "
      f"| {s['base']:.2f} / {s['regions']:.2f} / {s['refine']:.2f} / {s['check']:.2f} / {s['evaluate']:.2f} "
      f"| {s['total']:.2f} | {' '.join(str(t['base_vertices']) for t in j['base_trials'])} |")
PY
}
echo "| mesh | input V | base V | levels | SR V | PSNR dB | Hausdorff % diag | normal % | min angle deg | flipped | degenerate | s: base / regions / refine / check / evaluate | total s | bases tried |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for m in armadillo bunny00 lion-head elephant fandisk camel; do row "$m"; done
row armadillo --levels 5
