#!/usr/bin/env bash
# examples/run_verification.sh -- the engine's verification scenes, end to end, with plots.
#
# What it runs: every scene in examples/scenes/ through `granlab simulate` (a few
# seconds in all on 2 cores), then gnuplot draws
#   runs/verification/chung_ooi_test2.png  wall force against time (Hertz, Chung & Ooi test 2)
#   runs/verification/head_on.png          the two spheres' velocities through a damped impact
#   runs/verification/tumbling.png         body-frame spin of an asymmetric clump, energy drift
# How: bash examples/run_verification.sh [BUILD_DIR]   (default build)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
out=runs/verification
mkdir -p "$out"
for scene in examples/scenes/*.json; do
  name=$(basename "$scene" .json)
  "$build/granlab" simulate "$scene" -o "$out/$name"
done

gnuplot <<GP
set datafile separator ','
set terminal pngcairo size 900,600 noenhanced
set output '$out/chung_ooi_test2.png'
set title 'Chung & Ooi test 2: aluminium sphere (R = 0.1 m) on a rigid plane at 0.2 m/s'
set xlabel 'time (us)'; set ylabel 'normal force on the wall (kN)'
set label 1 'Hertz: F_max = 11.37 kN, t_c = 731.8 us' at graph 0.05, graph 0.92
plot '$out/chung_ooi_test2_aluminium/walls.csv' every ::1 using (\$2*1e6):(-\$8/1e3) with lines lw 2 title 'granlab'
set output '$out/head_on.png'
unset label 1
set title 'Linear head-on impact, damping ratio 0.1, tension cut-off: e = 0.744 (Schwager \& Poschel 2008)'
set xlabel 'time (us)'; set ylabel 'velocity along x (m/s)'
plot '$out/linear_head_on/bodies.csv' every ::1 using (\$3==0 ? \$2*1e6 : 1/0):11 with lines lw 2 title 'sphere 0', \
     '' every ::1 using (\$3==1 ? \$2*1e6 : 1/0):11 with lines lw 2 title 'sphere 1'
set output '$out/tumbling.png'
set title 'Torque-free asymmetric clump: rotational energy relative drift'
set xlabel 'time (s)'; set ylabel '(E - E0) / E0'
stats '$out/tumbling_clump/energy.csv' every ::1::1 using 4 name 'E0' nooutput
plot '$out/tumbling_clump/energy.csv' every ::1 using 2:((\$4-E0_max)/E0_max) with lines lw 2 title 'granlab'
GP
echo "verification scenes and plots in $out/"
