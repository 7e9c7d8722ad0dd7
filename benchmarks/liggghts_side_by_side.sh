#!/usr/bin/env bash
# benchmarks/liggghts_side_by_side.sh -- granlab and LIGGGHTS on the very same job.
#
# What it runs: bench_side_by_side (at_rest) builds 2,300 spheres jammed at 100 kPa
# without friction with granlab's laboratory, gives them friction 0.5, writes the packing,
# and steps it STEPS steps with every wall at rest at 1 and 2 threads; then LIGGGHTS 3.8.0
# (Debian's `liggghts`, installed here when missing) steps the same packing the same way
# (benchmarks/liggghts_side_by_side.py says what differs) on 1 process and on 2 MPI
# ranks. Each line gives steps per second and the contacts at the end (granlab: per
# particle, walls excluded; LIGGGHTS: the sum of its per-atom contact counts, walls
# included), so that both are seen to step a packing that stays jammed. The last lines
# give granlab / LIGGGHTS per core count.
#
# How: bash benchmarks/liggghts_side_by_side.sh [BUILD_DIR] [STEPS]   (defaults: build, 10000;
#      about 2 minutes)
set -euo pipefail
build=${1:-build}
steps=${2:-10000}
here=$(cd "$(dirname "$0")" && pwd)
bash "$here/need_package.sh" liggghts liggghts
out=$(mktemp -d)
results="$out/results.txt"
"$build/benchmarks/bench_side_by_side" "$out" spheres 2300 "$steps" at_rest | tee -a "$results"
python3 "$here/liggghts_side_by_side.py" "$out/packing.json" "$steps" "$out"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
for ranks in 1 2; do
  (cd "$out" && mpirun -np "$ranks" liggghts -in in.spheres -log "log.$ranks" >/dev/null)
  # the last thermo line (step atoms ke contacts cpu), then "Loop time of T on N procs for S steps ..."
  awk -v r="$ranks" '
    $1 ~ /^[0-9]+$/ && NF == 5 { contacts = $4 }
    /^Loop time of/ { printf "code=liggghts case=spheres_2300_at_rest threads=%d steps=%d seconds=%.3f steps_per_s=%.1f contact_count_sum=%s\n", r, $9, $4, $9 / $4, contacts }' \
    "$out/log.$ranks" | tee -a "$results"
done
awk '
  /steps_per_s=/ {
    for (i = 1; i <= NF; ++i) { split($i, kv, "="); v[kv[1]] = kv[2] }
    rate[v["code"] "," v["threads"]] = v["steps_per_s"]
  }
  END {
    for (t = 1; t <= 2; ++t) {
      g = rate["granlab," t]; l = rate["liggghts," t]
      if (g > 0 && l > 0) printf "ratio case=spheres_2300_at_rest threads=%d granlab_steps_per_s=%.1f liggghts_steps_per_s=%.1f granlab_over_liggghts=%.2f\n", t, g, l, g / l
    }
  }' "$results"
rm -rf "$out"
