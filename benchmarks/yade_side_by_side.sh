#!/usr/bin/env bash
# benchmarks/yade_side_by_side.sh -- granlab and YADE on the very same job, side by side.
#
# What it runs: for clumps (2,300 four-sphere P2 clumps) and spheres (2,300 spheres),
# bench_side_by_side builds and consolidates the specimen with granlab's laboratory,
# writes it at rest to packing.json, and shears it with granlab's true triaxial stage
# (b = 0.5, sigma3 = 100 kPa, I = 1e-3) for STEPS steps at 1 and 2 threads; then
# YADE 2023.02a (Debian's `yade`, installed here when missing) loads the same packing
# and runs the same shear for the same number of steps (benchmarks/yade_side_by_side.py)
# at 1 and 2 threads. Each line gives steps per second and the state at the end (wall
# stresses, particle contacts per particle), so that the two are seen to run the same
# physics; the last lines give granlab / YADE in steps per second per thread count.
#
# How: bash benchmarks/yade_side_by_side.sh [BUILD_DIR] [STEPS]   (defaults: build, 2000;
#      about 15 minutes, most of it YADE)
set -euo pipefail
build=${1:-build}
steps=${2:-2000}
here=$(cd "$(dirname "$0")" && pwd)
bash "$here/need_package.sh" yade yade
out=$(mktemp -d)
results="$out/results.txt"
for kind in clumps spheres; do
  "$build/benchmarks/bench_side_by_side" "$out/$kind" "$kind" 2300 "$steps" | tee -a "$results"
  for threads in 1 2; do
    yade -n -x -j "$threads" "$here/yade_side_by_side.py" "$out/$kind/packing.json" "$steps" 2>/dev/null |
      grep '^code=yade' | sed "s/threads=[0-9]*/threads=$threads/" | tee -a "$results"
  done
done
# ratios from the same run
awk '
  /steps_per_s=/ {
    for (i = 1; i <= NF; ++i) { split($i, kv, "="); v[kv[1]] = kv[2] }
    rate[v["code"] "," v["case"] "," v["threads"]] = v["steps_per_s"]; cases[v["case"]] = 1
  }
  END {
    for (c in cases) for (t = 1; t <= 2; ++t) {
      g = rate["granlab," c "," t]; y = rate["yade," c "," t]
      if (g > 0 && y > 0) printf "ratio case=%s threads=%d granlab_steps_per_s=%.1f yade_steps_per_s=%.1f granlab_over_yade=%.2f\n", c, t, g, y, g / y
    }
  }' "$results"
rm -rf "$out"
