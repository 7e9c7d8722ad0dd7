// engine/random.hpp -- deterministic random numbers, the same bits on every platform
// (SplitMix64, Steele, Lea & Flood 2014; the standard library's distributions are not
// specified bit for bit).
#pragma once

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <numbers>

namespace granlab {

class Rng {
 public:
  explicit Rng(uint64_t seed) : s_(seed) {}
  uint64_t next() {
    uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return (next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  // A rotation uniform on SO(3) (Shoemake 1992).
  Eigen::Quaterniond orientation() {
    const double u1 = uniform(), u2 = uniform(), u3 = uniform();
    const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
    const double t2 = 2 * std::numbers::pi * u2, t3 = 2 * std::numbers::pi * u3;
    return Eigen::Quaterniond(b * std::cos(t3), a * std::sin(t2), a * std::cos(t2), b * std::sin(t3));
  }
  uint64_t state() const { return s_; }

 private:
  uint64_t s_;
};

}  // namespace granlab
