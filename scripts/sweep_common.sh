# Shared by the sweeps over the CGAL samples (rd_sweep.sh, remesh_sweep.sh); sourced, not run.

# The commit the runs measure, and whether the working tree's code differs from it.
code_state() {
  local state
  state=$(git rev-parse --short HEAD)
  if [[ -n $(git status --porcelain -- src include apps 2>/dev/null) ]]; then
    state="$state with uncommitted changes in src/, include/ or apps/"
  fi
  echo "$state"
}

# "PATH VERTICES" for every sample in MESHES that srwave reads (polygon meshes are skipped: no
# --triangulate) with at least MIN vertices.
samples_with_vertices() {
  local build=$1 meshes=$2 min=$3 path vertices
  for path in "$meshes"/*.off "$meshes"/*.ply "$meshes"/*.stl; do
    vertices=$("$build/srwave" info "$path" --json 2> /dev/null |
      python3 -c 'import json,sys; print(json.load(sys.stdin)["vertices"])' 2> /dev/null) ||
      continue
    ((vertices >= min)) && echo "$path $vertices"
  done
  return 0
}

# Runs RUN_ONE PATH on every sample of samples_with_vertices BUILD MESHES MIN, announcing each as
# "LABEL: NAME (N vertices)": its stdout goes to TMP/NAME.json and NAME to TMP/done, or NAME and
# the last line of its stderr to TMP/failed.
sweep_samples() {
  local build=$1 meshes=$2 min=$3 tmp=$4 label=$5 run_one=$6 path vertices name
  samples_with_vertices "$build" "$meshes" "$min" > "$tmp/samples"
  while read -r path vertices <&3; do
    name=$(basename "$path")
    echo "$label: $name ($vertices vertices)" >&2
    if "$run_one" "$path" > "$tmp/$name.json" 2> "$tmp/$name.err"; then
      echo "$name" >> "$tmp/done"
    else
      echo "$name|$(tail -1 "$tmp/$name.err")" >> "$tmp/failed"
    fi
  done 3< "$tmp/samples"
}
