// engine/world.hpp -- a world of rigid multi-sphere clumps between rigid planar walls.
//
// The world knows nothing of soil tests. `step()` advances it by one time step:
//   neighbours (neighbours.cpp) -> contact forces (contacts.cpp) -> move bodies (sum onto
//   clumps, then integrate; integrate.cpp); the energy books in energy.cpp.
// Walls move with the velocity their owner gives them; the engine reports the force the
// particles' contacts exert on each wall.
#pragma once

#include "../clumps/clump_template.hpp"
#include "contact_law.hpp"
#include "material.hpp"
#include "parallel.hpp"

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace granlab {

class StateWriter;
class StateReader;

// Global (non-contact) damping of body motion, applied to each body's force and torque.
//   none
//   local    Cundall's local non-viscous damping: F_i -= alpha |F_i| sign(v_i) for each
//            component, likewise for the torque with the angular velocity (PFC, YADE);
//            alpha in [0, 1).
//   viscous  mass-proportional damping: F -= alpha m v, M -= alpha I omega; alpha in 1/s.
// Seed 004 table 2 gives "global damping 1.0" without its convention; granlab offers
// both forms and lets its user choose.
enum class GlobalDamping { none, local, viscous };

struct Wall {
  int axis = 0;              // 0, 1, 2 for x, y, z
  int side = 0;              // 0: the wall bounds the region from below (normal +axis),
                             // 1: from above (normal -axis)
  double position = 0;       // m, along the axis
  double velocity = 0;       // m/s, along the axis, set by the wall's owner
  int material = 0;          // index into World::materials
  // false: a reference plane that takes no contacts (its wall_force stays zero), placed
  // by its owner; switch with World::set_wall_active
  bool active = true;
  double normal_sign() const { return side == 0 ? 1.0 : -1.0; }
};

// A potential contact: a pair of sub-spheres (or a sub-sphere and a wall) within the
// neighbour skin, found at the last neighbour rebuild. The record is kept while the
// pair stays a candidate; its tangential spring is the contact's history. What the last
// force evaluation produced is in the parallel ContactLoad array (the force gather reads
// only that, so its stride is short).
//   pair:  the normal points from sub_a to sub_b, the force acts on sub_b (its opposite on sub_a)
//   wall:  sub_a is the sub-sphere, sub_b the wall; the normal points from the wall into
//          the sub-sphere and the force acts on the sub-sphere (its opposite on the wall)
struct Contact {
  uint64_t key;       // (sub_a << 32) | sub_b for a pair, sub_a < sub_b; (sub << 8) | wall
  uint32_t sub_a;     // global sub-sphere index (of side A of a pair; the sub-sphere of a wall contact)
  uint32_t sub_b;     // side B of a pair: global sub-sphere index; of a wall contact: the wall index
  uint32_t params;    // index into World::pair_params
  uint32_t touching;  // 1 when in contact at the last force evaluation
  Vec3 spring;        // N, tangential spring force on B, world frame (history)
  double overlap;     // m, at the last step while touching (0 once apart: a gap is not kept)
};
static_assert(sizeof(Contact) == 56, "Contact record layout changed: check cache use");

// One cache line each, aligned: the gather reads a body's side-B loads scattered over
// the array, and a 56-byte record straddled two lines seven times in eight.
struct alignas(64) ContactLoad {
  Vec3 force;           // N, total contact force at the last step (0 if apart), on the side the record names
  Vec3 point;           // m, contact point at the last step
  float friction_work;  // J, slip dissipation (sliding and rolling) during the last step (shared by both bodies)
  float damping_work;   // J, dashpot dissipation during the last step
  double unused = 0;    // the line's rest, zero (a checkpoint writes the records' bytes)
};
static_assert(sizeof(ContactLoad) == 64, "ContactLoad layout changed: check cache use");

// The contacts of one kind (sub-sphere pairs, or sub-spheres on walls), sorted by key:
// the records, their loads at the last step, and with rolling resistance (material.hpp)
// their couples, which are also the rolling history (zero while apart; empty when no
// pair of the world has rolling friction). Indexing and iteration give the records.
struct ContactList {
  std::vector<Contact> records;
  std::vector<ContactLoad> loads;
  std::vector<Vec3> couples;  // on the side the force acts on

  size_t size() const { return records.size(); }
  bool empty() const { return records.empty(); }
  Contact& operator[](size_t k) { return records[k]; }
  const Contact& operator[](size_t k) const { return records[k]; }
  auto begin() { return records.begin(); }
  auto end() { return records.end(); }
  auto begin() const { return records.begin(); }
  auto end() const { return records.end(); }
};

// One touching contact as the analysis reads it (World::for_each_touching): the force
// and couple act on `body` at `point`; their opposites act on `other` (a body), or on a
// wall when `other` is negative.
struct TouchingContact {
  uint32_t body;
  int64_t other;          // body index, or -1 - wall index
  const Contact& record;
  const ContactLoad& load;
  Vec3 couple;            // N m (zero without rolling resistance)
  double eff_radius;      // m, R* (the sub-sphere's radius on a wall)
  double min_radius;      // m, the smaller radius (the sub-sphere's on a wall)
};

// A force on a body from outside the contacts, acting at a point (world frame): it adds
// its force and its moment about the centroid to the body's, and enters the Love-Weber
// stress as a wall contact does. `through_wall`: the wall whose face the load is applied
// across in place of that wall's contacts (-1: none); a boundary's stress counts it.
struct PointLoad {
  uint32_t body;
  Vec3 force;  // N
  Vec3 point;  // m
  int through_wall = -1;
};

struct Energy {
  double kinetic_translation = 0;  // J, at the half step (leapfrog)
  double kinetic_rotation = 0;     // J
  double elastic = 0;              // J, stored in contact springs (and rolling springs) now
  double friction = 0;             // J, dissipated by Coulomb slip and rolling slip, accumulated
  double contact_damping = 0;      // J, dissipated by contact dashpots, accumulated
  double global_damping = 0;       // J, dissipated by global damping, accumulated
  double wall_work = 0;            // J, work done by the walls on the particles, accumulated
  double gravity_work = 0;         // J, work done by gravity, accumulated
  double external_work = 0;        // J, work done by World::point_loads, accumulated
  double initial_kinetic = 0;      // J, the bodies' kinetic energy before the first step (given, not worked in)
  // initial + work in - (stored + dissipated): zero for an exact bookkeeping, from the start
  double balance_error() const {
    return initial_kinetic + wall_work + gravity_work + external_work -
           (kinetic_translation + kinetic_rotation + elastic + friction + contact_damping +
            global_damping);
  }
};

// The run is no longer physical: a NaN, a runaway energy or an overlap beyond a
// fraction of a radius. The message says which body or contact and what was seen.
struct InstabilityError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct WorldSettings {
  double dt = 0;                     // s, time step
  double skin = 0;                   // m, neighbour-list skin; 0 at finalize: 0.1 * smallest sub-sphere radius
  Vec3 gravity = Vec3::Zero();       // m/s^2
  GlobalDamping damping = GlobalDamping::none;
  double damping_coefficient = 0;    // alpha, see GlobalDamping
  double max_overlap_ratio = 0.5;    // overlap / smaller radius beyond which the run stops
  bool rebuild_every_step = false;   // neighbour list rebuilt each step (for tests)
};

class World {
 public:
  // -- set-up -------------------------------------------------------------------
  int add_material(const Material& m);
  int add_template(const ClumpTemplate& t);
  // Adds a body of template `tmpl`, returns its id. Velocities in the world frame.
  int add_body(int tmpl, int material, const Vec3& position, const Quat& orientation,
               const Vec3& velocity = Vec3::Zero(), const Vec3& angular_velocity = Vec3::Zero());
  int add_wall(const Wall& w);
  // A wall made inactive takes no contacts from now on: its last step's contact forces
  // are taken out of the bodies' force, torque and contact count, its records are
  // dropped at a neighbour rebuild forced at the next step, and its wall_force is left
  // to its owner.
  void set_wall_active(int wall, bool active);
  // Freezes the set-up: pair parameter table, first neighbour list and sub-sphere poses.
  // Call after the last add_* and before step(). Throws std::invalid_argument on an
  // inconsistent world (no time step, incompatible contact laws).
  void finalize();

  // dt = fraction * min(sqrt(m_min / K_max), sqrt(I_min / (K_max l_max^2))) over the
  // bodies and material pairs (seed 004 eq. 6, plus the rotational limit of slender
  // clumps). For Hertz-Mindlin K_max is the tangent stiffness at an overlap of 1 % of
  // the smallest radius.
  double critical_time_step(double fraction = 0.33) const;
  // The largest normal or tangential stiffness of any pair that can meet (N/m), as used
  // by critical_time_step.
  double max_contact_stiffness() const;

  // -- the step -----------------------------------------------------------------
  void step();

  // The phases of step(), in its order, for the micro-benchmarks (benchmarks/
  // bench_phases.cpp); a step is these with the neighbour rebuild only when needed.
  bool needs_rebuild() const;
  void rebuild_neighbours();      // cell grid, candidate pairs, history carried over
  void compute_contact_forces();  // every candidate pair and wall contact, in parallel
  void move_bodies();             // force gather per body, integration, sub-sphere poses

  // -- state ----------------------------------------------------------------------
  WorldSettings settings;
  std::vector<Material> materials;
  std::vector<ClumpTemplate> templates;
  std::vector<ContactParams> pair_params;  // [material_a * n_materials + material_b]

  // bodies (hot data contiguous per quantity)
  std::vector<Vec3> position;          // m, centroid
  std::vector<Quat> orientation;       // body -> world, unit
  std::vector<Vec3> velocity;          // m/s, at the half step t - dt/2 (leapfrog)
  std::vector<Vec3> ang_momentum;      // kg m^2/s, world frame, at the half step
  std::vector<Vec3> ang_velocity;      // rad/s, world frame, at the half step
  std::vector<Vec3> force;             // N, total at the last force evaluation
  std::vector<Vec3> torque;            // N m, about the centroid, world frame
  // Loads on the bodies from outside the contacts (a pressure on a boundary), set by their
  // owner before a step and added to the contact forces in it (see PointLoad); their
  // work goes to Energy::external_work.
  std::vector<PointLoad> point_loads;
  std::vector<double> mass;            // kg
  std::vector<Vec3> inertia;           // kg m^2, principal moments (body frame)
  std::vector<int> body_template;
  std::vector<int> body_material;
  std::vector<uint32_t> first_sub;     // index of the body's first sub-sphere
  std::vector<Vec3> rotation_accum;    // rad, accumulated rotation vector sum(omega dt)
  std::vector<double> friction_dissipated;  // J, share of slip dissipation per body
  std::vector<int> contact_count;      // particle and wall contacts carrying force, last step

  // sub-spheres (numbered body by body: sub ids are stable as long as bodies are)
  std::vector<Vec3> sub_position;      // m, world frame, current
  std::vector<Vec3> sub_offset;        // m, body frame offset from the centroid
  std::vector<double> sub_radius;      // m
  std::vector<uint32_t> sub_body;      // owner

  std::vector<Wall> walls;
  std::vector<Vec3> wall_force;        // N, force of the particles' contacts on each wall, last step
  std::vector<int> wall_contact_count; // touching sub-sphere contacts on each wall, last step
  // m/s, the mean velocity along each wall's axis of the bodies touching it at the last
  // force evaluation, weighted by their normal contact forces (0 when none touch): the
  // speed at which the wall would keep its contacts' overlaps
  std::vector<double> wall_contact_velocity;

  ContactList pairs;          // sub-sphere pairs
  ContactList wall_contacts;  // sub-spheres on walls
  // some pair has rolling friction (set at finalize): the lists carry couples
  bool rolling_resistance() const { return rolling_; }
  // Calls fn(const TouchingContact&) for every touching contact, pairs then walls, each
  // in key order.
  template <class Fn>
  void for_each_touching(Fn&& fn) const;

  Energy energy;
  double time = 0;                     // s
  uint64_t step_count = 0;
  uint64_t rebuild_count = 0;

  int body_count() const { return static_cast<int>(position.size()); }
  int sub_count() const { return static_cast<int>(sub_position.size()); }
  // Bytes held by the world's arrays (capacity, not size): bodies, sub-spheres, contacts
  // and the neighbour bookkeeping.
  size_t memory_bytes() const;
  // Kinetic and elastic energy now (the accumulated terms are kept in `energy`).
  void update_energy_state();
  // After update_energy_state: throws InstabilityError when the stored energy (kinetic and
  // elastic) exceeds what the world was given and worked on by more than `factor` (and
  // 1e-12 J): energy from nowhere, the mark of a time step above the stable one or of a
  // stiffness met too suddenly. The message names the time step against the critical one.
  void check_energy_books(double factor = 2.0) const;

  // The whole state (set-up, bodies, contacts with their histories, neighbour
  // bookkeeping, energy books, counters) as bytes, and back: a loaded world steps on bit
  // for bit as the saved one (engine/world_state.cpp).
  void save(StateWriter& out) const;
  void load(StateReader& in);

  // Per-phase wall-clock seconds, accumulated.
  struct Timers {
    double neighbours = 0;  // displacement check and rebuilds of the neighbour list
    double forces = 0;      // contact forces (pairs and walls), wall forces
    double bodies = 0;      // force gather onto the clumps and integration
  } timers;

 private:
  friend struct WorldInternals;
  bool finalized_ = false;
  bool rebuild_pending_ = false;       // a wall was switched: rebuild at the next step
  bool rolling_ = false;               // some pair has rolling friction (set at finalize)
  std::vector<Vec3> load_force_, load_torque_;  // point_loads summed per body (scratch)
  // neighbour-list bookkeeping
  std::vector<Vec3> ref_position_;     // centroids at the last rebuild
  std::vector<double> turn_since_rebuild_;  // rad, sum |omega| dt since the last rebuild
  std::vector<double> wall_ref_;       // wall positions at the last rebuild
  std::vector<double> body_reach_;     // max |offset| of a body's sub-spheres
  // body -> contact index (CSR), sign +1 if the body is side B, -1 if side A
  std::vector<uint32_t> body_contact_start_;
  std::vector<uint32_t> body_contact_entry_;  // (contact index << 1) | (is_b ? 1 : 0)
  std::vector<uint32_t> body_wall_start_;
  // 1 where the pair touched at the last force evaluation, 0 where it is apart (a dense
  // copy of Contact::touching, so that the gather skips the apart ones, about 70 % of
  // the candidates, without reading their loads)
  std::vector<uint8_t> pair_touching_;
  // the sub-spheres (a, b) of each pair, a dense copy of Contact::sub_a and sub_b: the
  // force phase tests every candidate's distance from these 8 bytes and the touching
  // flag above, and reads the 56-byte record only of the touching ones
  std::vector<std::array<uint32_t, 2>> pair_subs_;
  void index_pairs();  // pair_subs_ and pair_touching_ from the records (after a rebuild or a load)
  // The threads' shares of the pair chunks and of the body blocks, by their cost at the
  // last rebuild (engine/parallel.hpp; derived, so not saved: an even split until the
  // next rebuild after a load, with the same results)
  BlockBalance pair_balance_, body_balance_;
  void set_balances();
  double max_overlap_ratio_seen_ = 0;
  double max_displacement_ = 0;        // m, bound on sub-sphere travel since the rebuild
  double max_stiffness_ = 0;           // N/m, max_contact_stiffness() frozen at finalize
  // Per-body constants of the integration, derived from mass, inertia and dt (so not
  // part of the saved state): made again whenever dt or the body count differs from
  // the one they were made for, and after a load.
  struct MotionConstants {
    double dt = 0;                      // s, the time step they were made for (0: none)
    std::vector<double> dt_over_mass;   // s/kg
    std::vector<Vec3> inv_inertia;      // 1/(kg m^2), body frame
    std::vector<char> isotropic;        // equal principal moments (a sphere): one exact rotation
  } motion_;
  void prepare_motion_constants();

  // Material pairs (a <= b) that can touch: a body material with a body or wall material.
  std::vector<std::pair<size_t, size_t>> meeting_materials() const;
  void gather_body(size_t i, double& friction_work, double& damping_work);
  void update_sub_positions();
  void check_health() const;
  void rebuild_list(ContactList& list, const std::vector<std::vector<uint64_t>>& keys, bool wall);
  // The wall contacts of the force phase, in blocks of kReductionBlock records: one
  // block's contacts, its sums on each wall into `sums` (returns its worst overlap
  // ratio; from any thread of the phase), and the blocks' sums added in block order into
  // wall_force, wall_contact_count, the wall work and velocities.
  struct WallSum;  // a block's sums on one wall (contacts.cpp)
  double wall_contact_block(size_t block, WallSum* sums);
  void sum_wall_blocks();
  // the calling thread's scratch: 0, the blocks' sums on the walls; 1, the walls' totals
  static std::vector<WallSum>& wall_scratch(int which);
  // every field of the state, in one order (world_state.cpp)
  template <class IO, class W>
  static void state_fields(IO& io, W& w);
};

template <class Fn>
void World::for_each_touching(Fn&& fn) const {
  const Vec3 none = Vec3::Zero();
  for (size_t k = 0; k < pairs.size(); ++k) {
    const Contact& c = pairs[k];
    if (!c.touching) continue;
    const double ra = sub_radius[c.sub_a], rb = sub_radius[c.sub_b];
    fn(TouchingContact{sub_body[c.sub_b], sub_body[c.sub_a], c, pairs.loads[k], rolling_ ? pairs.couples[k] : none,
                       ra * rb / (ra + rb), ra < rb ? ra : rb});
  }
  for (size_t k = 0; k < wall_contacts.size(); ++k) {
    const Contact& c = wall_contacts[k];
    if (!c.touching) continue;
    const double r = sub_radius[c.sub_a];
    fn(TouchingContact{sub_body[c.sub_a], -1 - static_cast<int64_t>(c.sub_b), c, wall_contacts.loads[k],
                       rolling_ ? wall_contacts.couples[k] : none, r, r});
  }
}

// Effective mass of a contact between bodies of masses ma and mb; mb = 0 means a wall.
inline double effective_mass(double ma, double mb) { return mb > 0 ? ma * mb / (ma + mb) : ma; }

}  // namespace granlab
