// app/config/scene.hpp -- a scene: a world described in JSON, for `granlab simulate`.
//
// {
//   "materials": { NAME: {                 // one entry per material
//       "model": "linear" | "hertz_mindlin",
//       "density": kg/m^3 (2650), "friction": mu (0.5),
//       linear:        "kn": N/m (2e10), "ks": N/m (1.3e10), "damping_ratio": (0.1),
//                      "tangential_damping_ratio": (0)
//       hertz_mindlin: "young": Pa, "poisson": -, "restitution": (1),
//                      "tangential_damping": true (Tsuji tangential dashpot)
//       "rigid": false (walls: no compliance), "tension_cutoff": true,
//       "rolling_friction": mu_r (0: none), "rolling_stiffness": beta_r (1, at most 1):
//                      rolling resistance, engine/material.hpp } },
//   "templates": { NAME: { "spheres": [[x, y, z, r], ...] } },   // metres, any frame
//   "bodies": [ { "template": NAME, "material": NAME, "position": [x, y, z],
//                 "orientation": [w, x, y, z] (identity), "velocity": [..] (0),
//                 "angular_velocity": [..] (0, world frame) } ],
//   "walls": [ { "axis": "x"|"y"|"z", "side": "min"|"max", "position": m,
//                "velocity": m/s (0), "material": NAME } ],
//   "time_step": seconds | { "fraction": f },   // f * critical_time_step (0.33)
//   "steps": N, "output_every": K,
//   "gravity": [0, 0, 0], "skin": m (WorldSettings: 0.1 * smallest radius),
//   "global_damping": { "model": "none"|"local"|"viscous", "coefficient": alpha (local:
//                       0.2, lab/defs.hpp; viscous: required, 1/s) } (none without it)
// }
// The body's `position` is the centroid of its template's union volume; `orientation`
// turns the template from the frame its spheres were written in.
#pragma once

#include "../../engine/world.hpp"
#include "../../lab/defs.hpp"
#include "json_reader.hpp"

#include <memory>

namespace granlab {

struct SceneRun {
  long steps = 0;
  long output_every = 1;
};

// Reads materials, templates, bodies, walls and settings into a finalized world.
// Throws ConfigError naming the JSON path of any bad value.
std::unique_ptr<World> build_scene(const Json& scene, SceneRun& run);

// Pieces shared with the laboratory configs.
Material read_material(const JsonNode& node, const std::string& name);
ClumpTemplate read_template(const JsonNode& node, const std::string& name);
// global_damping: a model omitted is the fallback's, a local coefficient omitted the
// fallback's (or DampingDef's).
DampingDef read_global_damping(const JsonNode& node, const DampingDef& fallback);
// time_step: {"fraction": f} | seconds | {"seconds": dt, "above_critical": true}.
TimeStepDef read_time_step(const JsonNode& node);

}  // namespace granlab
