# benchmarks/liggghts_side_by_side.py -- the LIGGGHTS half of a side-by-side: the packing
# that `bench_side_by_side DIR spheres N STEPS at_rest` wrote, as a LIGGGHTS data file
# and input script.
#
# Run by benchmarks/liggghts_side_by_side.sh as
#   python3 benchmarks/liggghts_side_by_side.py DIR/packing.json STEPS DIR
# which writes DIR/data.spheres and DIR/in.spheres. The job is granlab's "at rest" one:
# the same spheres at the same places (a packing jammed at 100 kPa without friction, so
# that the tangential springs the export cannot carry are zero), the six walls at rest at
# the same positions, the same time step and neighbour skin, linear contacts of the same
# normal and tangential stiffness (hooke/stiffness, a tangential history), friction 0.5
# between grains and none on the walls, a normal dashpot. What differs, by what LIGGGHTS
# offers:
# - its dashpot is one coefficient per type pair (absolute_damping), set for the median
#   grain as granlab's 2 zeta sqrt(m* kn) gives it (m* = m/2 between grains, m at a wall);
#   granlab's follows each pair's masses;
# - it has no Cundall local damping (granlab's 0.1 is a few operations per body and step);
# - its walls are primitive planes (wall/gran), not meshes;
# - its parallelism is MPI ranks (domain decomposition), granlab's OpenMP threads.
import json
import math
import sys

packing_file, steps, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
pk = json.load(open(packing_file))
lo, hi = pk["walls"]["lo"], pk["walls"]["hi"]
spheres = [c[0] for c in pk["clumps"] if len(c) == 1]
if len(spheres) != len(pk["clumps"]):
    sys.exit("liggghts_side_by_side.py: the packing holds clumps; LIGGGHTS here takes spheres only")
margin = 4 * max(s[3] for s in spheres)
with open(f"{out}/data.spheres", "w") as f:
    f.write("granlab packing for the LIGGGHTS side-by-side\n\n")
    f.write(f"{len(spheres)} atoms\n2 atom types\n\n")
    for k, axis in enumerate("xyz"):
        f.write(f"{lo[k] - margin:.12g} {hi[k] + margin:.12g} {axis}lo {axis}hi\n")
    f.write("\nAtoms\n\n")
    for i, (x, y, z, r) in enumerate(spheres, start=1):
        f.write(f"{i} 1 {2 * r:.12g} {pk['density']:.12g} {x:.12g} {y:.12g} {z:.12g}\n")

zeta, kn, ks, m = pk["damping_ratio"], pk["kn"], pk["ks"], pk["median_mass"]
c_pair, c_wall = 2 * zeta * math.sqrt(0.5 * m * kn), 2 * zeta * math.sqrt(m * kn)
mu = pk["friction"]
model = "model hooke/stiffness tangential history"
options = "absolute_damping on tangential_damping off limitForce on"  # after the wall style's arguments
walls = []
for k, axis in enumerate("xyz"):
    walls.append(f"fix w{axis}lo all wall/gran {model} primitive type 2 {axis}plane {lo[k]:.12g} {options}")
    walls.append(f"fix w{axis}hi all wall/gran {model} primitive type 2 {axis}plane {hi[k]:.12g} {options}")
with open(f"{out}/in.spheres", "w") as f:
    f.write(f"""# the packing of {packing_file}, {steps} steps with the walls at rest
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
read_data {out}/data.spheres
neighbor {pk["skin"]:.12g} bin
neigh_modify delay 0
fix m1 all property/global kn peratomtypepair 2 {kn:.12g} {kn:.12g} {kn:.12g} {kn:.12g}
fix m2 all property/global kt peratomtypepair 2 {ks:.12g} {ks:.12g} {ks:.12g} {ks:.12g}
fix m3 all property/global gamman_abs peratomtypepair 2 {c_pair:.12g} {c_wall:.12g} {c_wall:.12g} {c_wall:.12g}
fix m4 all property/global gammat_abs peratomtypepair 2 0 0 0 0
fix m5 all property/global coefficientFriction peratomtypepair 2 {mu:.12g} 0 0 0
pair_style gran {model} {options}
pair_coeff * *
timestep {pk["dt"]:.12g}
{chr(10).join(walls)}
fix integr all nve/sphere
compute zc all contact/atom
compute zsum all reduce sum c_zc
thermo_style custom step atoms ke c_zsum cpu
thermo {max(1, steps // 4)}
run {steps}
""")
