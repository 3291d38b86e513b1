#!/usr/bin/env bash
# The main job on a sample mesh: installs and builds what it needs, remeshes the mesh into a
# semi-regular (SR) one, encodes it into progressive .srw files at a few rates, decodes them (and
# a prefix of one, and one patch alone), measures each against the input and prints the
# rate-distortion table next to Draco's.
# Usage: scripts/demo.sh [MESH [OPTION...]]: the OPTIONs go to every `srwave encode` and `srwave
# rd` (default: the CGAL sample fandisk.off, a CAD part: the automatic --creases keeps its creases
# on base edges and cuts the patches along them). Outputs: build/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh >/dev/null
build_dir=${SRWAVE_BUILD_DIR:-build}
srwave="$build_dir/srwave"
mesh=${1:-$build_dir/data-cache/data/meshes/fandisk.off}
shift || true
options=("$@")
out="$build_dir/demo"
mkdir -p "$out"
name=$(basename "${mesh%.*}")
vertices=$("$srwave" info "$mesh" --json | sed -n 's/^  "vertices": \([0-9]*\),*$/\1/p')

echo "== input"
"$srwave" info "$mesh" | sed -n '1,3p'
if [[ ${#options[@]} -gt 0 ]]; then echo "options: ${options[*]}"; fi
echo
echo "== remesh into a semi-regular mesh and encode everything (the quantisation floor)"
"$srwave" encode "$mesh" -o "$out/$name-full.srw" --sr-output "$out/$name-sr.ply" ${options[@]+"${options[@]}"}
echo
echo "== encode the SR mesh at a few rates (bits per input vertex), decode, measure against the input"
printf '%8s %9s %12s %14s\n' "bpv" "bytes" "PSNR dB" "Hausdorff %"
for bpv in 1 2 4 8; do
  bytes=$(awk -v b="$bpv" -v v="$vertices" 'BEGIN { printf "%d", b * v / 8 }')
  if ! "$srwave" encode "$out/$name-sr.ply" -o "$out/$name-$bpv.srw" --bytes "$bytes" \
      ${options[@]+"${options[@]}"} >/dev/null 2>"$out/err.txt"; then
    printf '%8s %9s   %s\n' "$bpv" "$bytes" "$(cat "$out/err.txt")"
    continue
  fi
  "$srwave" decode "$out/$name-$bpv.srw" -o "$out/$name-$bpv.ply" >/dev/null
  d=$("$srwave" distance "$mesh" "$out/$name-$bpv.ply")
  psnr=$(echo "$d" | sed -n 's/^PSNR *\([0-9.]*\).*/\1/p')
  haus=$(echo "$d" | sed -n 's/^Hausdorff.*(\([0-9.e-]*\) %.*/\1/p')
  printf '%8s %9s %12s %14s\n' "$bpv" "$(stat -c %s "$out/$name-$bpv.srw")" "$psnr" "$haus"
done
echo
echo "== progressive: the first third of the 8 bpv file, and patch 0 alone"
if [[ -f "$out/$name-8.srw" ]]; then
  size=$(stat -c %s "$out/$name-8.srw")
  "$srwave" decode "$out/$name-8.srw" -o "$out/$name-prefix.ply" --bytes $((size / 3))
  "$srwave" distance "$mesh" "$out/$name-prefix.ply" | tail -1
  "$srwave" decode "$out/$name-8.srw" -o "$out/$name-patch0.ply" --patches '0:all,*:0'
  "$srwave" info "$out/$name-8.srw" | sed -n '4p'
fi
echo
echo "== rate-distortion against Draco (same input, one run; table: $out/$name-rd.csv)"
"$srwave" rd "$mesh" --draco -o "$out/$name-rd.csv" ${options[@]+"${options[@]}"}
echo
echo "outputs in $out"
