#!/usr/bin/env bash
# The MPI runner's efficiency on this machine: one campaign run three ways in one
# invocation. The campaign: `quick` (default), four independent runs of the quick
# example's specimen on packing seeds 1-4; or `seed_sweep STRAIN`, the seed b-sweep's five
# runs (examples/seed_b_sweep.json: 2,300 P2 clumps, one shared preparation, b = 0 to 1)
# sheared to STRAIN (e.g. 0.02) instead of 0.2. The three ways:
#   pool   granlab run -t 2            two forked runs at a time, 1 thread each (one machine)
#   omp    granlab run -j 1 -t 2       one run at a time on 2 OpenMP threads
#   mpi    mpirun -n 3 granlab run -t 1   rank 0 hands out runs, 2 ranks x 1 thread
# and checks that the three give the same macro.csv bytes.
#   bash benchmarks/mpi_efficiency.sh build [ROUNDS] [quick | seed_sweep STRAIN]
set -euo pipefail
build=${1:-build}
rounds=${2:-1}
which=${3:-quick}
strain=${4:-0.02}
granlab=$(realpath "$build/granlab")
src=$(realpath "$(dirname "$0")/..")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 - "$src/examples" "$work/c.json" "$which" "$strain" <<'PY'
import json, sys
examples, out, which, strain = sys.argv[1:5]
if which == "quick":
    c = json.load(open(examples + "/quick_true_triaxial.json"))
    c["sweep"] = {"/specimen/seed": [1, 2, 3, 4]}
elif which == "seed_sweep":
    c = json.load(open(examples + "/seed_b_sweep.json"))
    c["stages"][-1]["axial_strain"] = float(strain)
else:
    sys.exit("campaign: quick or seed_sweep, not " + which)
c["name"] = "mpi_efficiency"
c["output"]["frames"] = 0
json.dump(c, open(out, "w"), indent=1)
PY
[ "$(id -u)" -eq 0 ] && export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
cd "$work"
calc() { python3 -c "print($1)"; }
seconds() { local t0 t1; t0=$(date +%s.%N); "$@" > /dev/null 2>&1; t1=$(date +%s.%N); calc "$t1 - $t0"; }
for r in $(seq 1 "$rounds"); do
  rm -rf pool omp mpi
  p=$(seconds "$granlab" run c.json -o pool -q -t 2)
  o=$(seconds "$granlab" run c.json -o omp -q -j 1 -t 2)
  m=$(seconds mpirun --oversubscribe -n 3 "$granlab" run c.json -o mpi -q -t 1)
  for d in pool/*/; do
    n=$(basename "$d")
    cmp -s "pool/$n/macro.csv" "omp/$n/macro.csv" && cmp -s "pool/$n/macro.csv" "mpi/$n/macro.csv" \
      || { echo "$n: the three runners differ"; exit 1; }
  done
  printf 'round %d: pool (2 runs x 1 thread) %.1f s, omp (1 run x 2 threads) %.1f s, mpi (2 ranks x 1 thread) %.1f s; mpi/omp %.2f, mpi/pool %.2f; macro.csv identical\n' \
    "$r" "$p" "$o" "$m" "$(calc "$m / $o")" "$(calc "$m / $p")"
done
