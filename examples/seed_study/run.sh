#!/usr/bin/env bash
# examples/seed_study/run.sh -- the seed study on the localising slab (issue 18), end to
# end: its campaigns, then SEED_STUDY.md.
#
# What it runs, seed by seed (so that every factor of the study has its first seeds
# before any has its last), each campaign resumable and skipping complete runs:
#   plane_strain/  examples/localising_slab_seeds.json       plane strain, seeds 1-8
#   b_sweep/       examples/seed_study/b_sweep.json          b = 0, 0.25, 0.5, 0.75, 1
#   shapes/        examples/seed_study/shapes.json           P1 / P2 / P3 at e0 0.78, b = 0.5
#   confinement/   examples/seed_study/confinement.json      sigma3 100 / 500 / 1000 kPa, Hertz-Mindlin
# and after every seed `granlab study OUT -o OUT/study`, which writes
# OUT/study/SEED_STUDY.md (the papers' conclusions against granlab, point by point),
# study.json and figures/ (CSV and PNG), and each campaign's report.html.
# Cost: about an hour per run on one core of a 2-core machine, 13 runs per seed
# (the b sweep's five share one preparation): about 100 run-hours for eight seeds.
# Stopped (Ctrl-C, SIGTERM), it keeps its checkpoints; run it again to continue.
#
# How: bash examples/seed_study/run.sh [BUILD_DIR] [OUT_DIR]     (default build, runs/seed_study)
#      SEEDS="1 2" bash examples/seed_study/run.sh                 (only these packing seeds)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
out=${2:-runs/seed_study}
seeds=${SEEDS:-1 2 3 4 5 6 7 8}
mkdir -p "$out"
for s in $seeds; do
  "$build/granlab" run examples/localising_slab_seeds.json -o "$out/plane_strain" --only "seed=$s"
  "$build/granlab" run examples/seed_study/b_sweep.json -o "$out/b_sweep" --only "seed=${s}_*"
  "$build/granlab" run examples/seed_study/shapes.json -o "$out/shapes" --only "*_seed=$s"
  "$build/granlab" run examples/seed_study/confinement.json -o "$out/confinement" --only "seed=${s}_*"
  "$build/granlab" study "$out" -o "$out/study"
done
echo "seed study: $out/study/SEED_STUDY.md"
