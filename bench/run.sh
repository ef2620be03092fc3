#!/usr/bin/env bash
# Timings: the default scene, the BVH against the brute force on a small scene (same image,
# byte for byte), FFT ocean generation (256² and 512², OBJ written), and optionally the 131k-triangle 1080p frame (`--full`, minutes).
# Prints each run's wall time and the median of N runs. Usage: bench/run.sh [N] [--full]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-3}
cargo build --release -q
bin=target/release/sunshaft
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
time_it() { # label, then the command; prints the label, every time, the median
  local label=$1; shift
  local ts=()
  for _ in $(seq "$n"); do
    local t0; t0=$(date +%s%N)
    "$@" >/dev/null 2>&1
    ts+=("$(awk -v d=$(( $(date +%s%N) - t0 )) 'BEGIN {printf "%.2f", d / 1e9}')")
  done
  printf '%-40s %s  median %s s\n' "$label" "${ts[*]}" "$(printf '%s\n' "${ts[@]}" | median)"
}
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores"
time_it "default scene, 960x540" $bin render -q -o "$out/default.exr"
small=(--no-png --set camera.width=160 --set camera.height=90 --set surface.waves.resolution=65
       --set surface.waves.size=32 "--set=camera.position=[0,-5,8]" "--set=camera.look_at=[0,2,-2]")
time_it "8k triangles, 160x90, accel = bvh" $bin render -q "${small[@]}" --set render.accel=bvh -o "$out/bvh.exr"
time_it "8k triangles, 160x90, accel = none" $bin render -q "${small[@]}" --set render.accel=none -o "$out/none.exr"
cmp -s "$out/bvh.exr" "$out/none.exr" && echo "bvh and none images: byte-identical" || echo "bvh and none images DIFFER"
for res in 256 512; do
  time_it "ocean N=$res, one frame + OBJ" $bin ocean -q --frames 1 --set surface.ocean.resolution=$res \
    "--set=surface.ocean.tiles=[1,1]" -o "$out/ocean$res.#.obj"
done
if [[ " $* " == *" --full "* ]]; then
  time_it "131k triangles, 1920x1080 (bench/frame-131k.toml)" $bin render -q bench/frame-131k.toml -o "$out/frame.exr"
fi
