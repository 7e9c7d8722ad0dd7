#include "csv_output.hpp"

#include <stdexcept>

namespace granlab {

namespace {

std::FILE* open_csv(const std::string& path, const char* header) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path);
  std::fputs(header, f);
  return f;
}

}  // namespace

SceneRecorder::SceneRecorder(const std::string& dir) {
  bodies_ = open_csv(dir + "/bodies.csv",
                     "step,time,id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz\n");
  walls_ = open_csv(dir + "/walls.csv", "step,time,wall,position,velocity,fx,fy,fz\n");
  energy_ = open_csv(dir + "/energy.csv",
                     "step,time,kinetic_translation,kinetic_rotation,elastic,friction,"
                     "contact_damping,global_damping,wall_work,gravity_work,balance_error\n");
}

SceneRecorder::~SceneRecorder() { close(); }

void SceneRecorder::close() {
  for (std::FILE** f : {&bodies_, &walls_, &energy_})
    if (*f) {
      std::fclose(*f);
      *f = nullptr;
    }
}

void SceneRecorder::sample(World& w) {
  const unsigned long long step = w.step_count;
  for (int i = 0; i < w.body_count(); ++i) {
    const Vec3& x = w.position[i];
    const Quat& q = w.orientation[i];
    const Vec3& v = w.velocity[i];
    const Vec3& o = w.ang_velocity[i];
    std::fprintf(bodies_,
                 "%llu,%.17g,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                 step, w.time, i, x.x(), x.y(), x.z(), q.w(), q.x(), q.y(), q.z(), v.x(), v.y(),
                 v.z(), o.x(), o.y(), o.z());
  }
  for (size_t k = 0; k < w.walls.size(); ++k) {
    const Vec3& f = w.wall_force[k];
    std::fprintf(walls_, "%llu,%.17g,%zu,%.17g,%.17g,%.17g,%.17g,%.17g\n", step, w.time, k,
                 w.walls[k].position, w.walls[k].velocity, f.x(), f.y(), f.z());
  }
  w.update_energy_state();
  const Energy& e = w.energy;
  std::fprintf(energy_, "%llu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", step,
               w.time, e.kinetic_translation, e.kinetic_rotation, e.elastic, e.friction,
               e.contact_damping, e.global_damping, e.wall_work, e.gravity_work, e.balance_error());
}

}  // namespace granlab
