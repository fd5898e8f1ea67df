// Sample sets for the math identity tests (STYLE.md section 7). Every set starts with the hard
// cases -- identity, 1e-9 rad, 90 deg, pi, pi - 1e-6, antipodal quaternion pairs -- and ends with
// seeded random draws. Each sample carries a label; tests put it in SCOPED_TRACE, so a failure
// names the case and, for random draws, the seed. Reproduce or vary with SKELPIPE_TEST_SEED=N.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "skelpipe/math/quat.h"
#include "skelpipe/math/se3.h"
#include "skelpipe/math/so3.h"
#include "skelpipe/math/types.h"

namespace skelpipe::samples {

inline constexpr double kPi = std::numbers::pi;

template <typename T>
struct Labeled {
  std::string label;
  T value;
};

inline std::uint64_t seed() {
  static const std::uint64_t s = [] {
    const char* env = std::getenv("SKELPIPE_TEST_SEED");
    return env ? std::strtoull(env, nullptr, 10) : std::uint64_t{20240611};
  }();
  return s;
}

// One generator per sample set (stream), so adding draws to one set does not shift another.
inline std::mt19937_64 rng(std::uint64_t stream) {
  return std::mt19937_64(seed() * 1000003u + stream);
}

inline std::string random_label(const char* what, int i) {
  return std::string("random ") + what + " #" + std::to_string(i) + " (SKELPIPE_TEST_SEED=" +
         std::to_string(seed()) + ")";
}

inline Vec3 unit(const Vec3& v) { return v / std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }

inline Vec3 random_unit_vector(std::mt19937_64& g) {
  std::normal_distribution<double> n;
  for (;;) {
    const Vec3 v(n(g), n(g), n(g));
    const double len = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
    if (len > 1e-3) return v / len;
  }
}

// Uniform on SO(3): a normalised 4D Gaussian.
inline Quat random_unit_quat(std::mt19937_64& g) {
  std::normal_distribution<double> n;
  for (;;) {
    const Quat q = Quat::xyzw(n(g), n(g), n(g), n(g));
    if (q.norm() > 1e-3) return q.normalized();
  }
}

inline constexpr int kRandomDraws = 40;

// Rotation vectors, all with |w| < pi (so log(exp(w)) == w is an identity on them).
inline std::vector<Labeled<Vec3>> rotvecs_below_pi() {
  const Vec3 diag = unit(Vec3(1, 1, 1));
  const Vec3 skew = unit(Vec3(0.3, -0.5, 0.8));
  std::vector<Labeled<Vec3>> out = {
      {"zero", Vec3(0.0)},
      {"1e-9 rad about x", Vec3(1e-9, 0, 0)},
      {"1e-9 rad about a skew axis", 1e-9 * skew},
      {"1e-12 rad about a skew axis", 1e-12 * skew},
      {"just below the exp series threshold", 0.999999 * So3::kExpSeriesBelow * skew},
      {"just above the exp series threshold", 1.000001 * So3::kExpSeriesBelow * skew},
      {"1e-6 rad about y", Vec3(0, 1e-6, 0)},
      {"90 deg about z", Vec3(0, 0, kPi / 2)},
      {"2 rad about the diagonal", 2.0 * diag},
      {"pi - 1e-6 about x", Vec3(kPi - 1e-6, 0, 0)},
      {"pi - 1e-6 about a skew axis", (kPi - 1e-6) * skew},
      {"pi - 1e-9 about the diagonal", (kPi - 1e-9) * diag},
  };
  auto g = rng(1);
  std::uniform_real_distribution<double> angle(0.0, kPi - 1e-3);
  for (int i = 0; i < kRandomDraws; ++i)
    out.push_back({random_label("rotvec", i), angle(g) * random_unit_vector(g)});
  return out;
}

// Rotations: everything in rotvecs_below_pi(), plus exact 180-degree turns (where the sign of
// the log is a choice) and uniformly random rotations.
inline std::vector<Labeled<So3>> rotations() {
  std::vector<Labeled<So3>> out;
  for (const auto& [label, w] : rotvecs_below_pi()) out.push_back({label, So3::exp(w)});
  out.push_back({"pi about x", So3::from_quat(Quat::xyzw(1, 0, 0, 0))});
  out.push_back({"pi about y", So3::from_quat(Quat::xyzw(0, 1, 0, 0))});
  out.push_back({"pi about z", So3::from_quat(Quat::xyzw(0, 0, 1, 0))});
  out.push_back({"pi about the diagonal", So3::exp(kPi * unit(Vec3(1, 1, 1)))});
  out.push_back({"pi about (1, -1, 0)", So3::exp(kPi * unit(Vec3(1, -1, 0)))});
  out.push_back({"pi + 1e-6 (wraps)", So3::exp((kPi + 1e-6) * unit(Vec3(0.2, 0.9, -0.4)))});
  auto g = rng(2);
  for (int i = 0; i < kRandomDraws; ++i)
    out.push_back({random_label("rotation", i), So3::from_quat(random_unit_quat(g))});
  return out;
}

// Unit quaternions in antipodal pairs: q and -q of every rotation above (w < 0 included).
inline std::vector<Labeled<Quat>> quats() {
  std::vector<Labeled<Quat>> out;
  for (const auto& [label, r] : rotations()) {
    out.push_back({label, r.quat()});
    out.push_back({label + ", negated", -r.quat()});
  }
  return out;
}

inline std::vector<Labeled<Vec3>> points() {
  std::vector<Labeled<Vec3>> out = {{"origin", Vec3(0.0)},
                                    {"x", Vec3(1, 0, 0)},
                                    {"far", Vec3(1e3, -2e3, 5e2)},
                                    {"small", Vec3(1e-6, 2e-6, -3e-6)}};
  auto g = rng(3);
  std::normal_distribution<double> n(0.0, 2.0);
  for (int i = 0; i < 8; ++i) out.push_back({random_label("point", i), Vec3(n(g), n(g), n(g))});
  return out;
}

// Twists xi = (v, w), all with |w| < pi (so Se3 log(exp(xi)) == xi).
inline std::vector<Labeled<Twist>> twists() {
  const Vec3 skew = unit(Vec3(0.3, -0.5, 0.8));
  std::vector<Labeled<Twist>> out = {
      {"zero", Twist{}},
      {"pure translation", Twist{Vec3(0.5, -1.0, 2.0), Vec3(0.0)}},
      {"pure rotation", Twist{Vec3(0.0), Vec3(0.1, 0.7, -0.3)}},
      {"1e-9 rad with translation", Twist{Vec3(0.4, 0.2, -0.9), 1e-9 * skew}},
      {"just below the Se3 series threshold",
       Twist{Vec3(1, 2, 3), 0.999999 * Se3::kSeriesBelow * skew}},
      {"just above the Se3 series threshold",
       Twist{Vec3(1, 2, 3), 1.000001 * Se3::kSeriesBelow * skew}},
      {"revolute about z through (1, 2, 0), 1 rad",
       revolute_twist(Vec3(0, 0, 1), Vec3(1, 2, 0))},
      {"pi - 1e-6 about a skew axis", Twist{Vec3(-0.3, 0.8, 0.1), (kPi - 1e-6) * skew}},
      {"screw along the axis", Twist{2.0 * skew, 1.5 * skew}},
  };
  auto g = rng(4);
  std::uniform_real_distribution<double> angle(0.0, kPi - 1e-3);
  std::normal_distribution<double> n;
  for (int i = 0; i < kRandomDraws / 2; ++i)
    out.push_back({random_label("twist", i),
                   Twist{Vec3(n(g), n(g), n(g)), angle(g) * random_unit_vector(g)}});
  return out;
}

inline std::vector<Labeled<Se3>> rigid_motions() {
  std::vector<Labeled<Se3>> out = {
      {"identity", Se3()},
      {"pure translation", Se3(So3(), Vec3(1, -2, 3))},
      {"1e-9 rad rotation with translation", Se3(So3::exp(Vec3(1e-9, 0, 0)), Vec3(0.1, 0.2, 0.3))},
      {"pi about y with translation", Se3(So3::from_quat(Quat::xyzw(0, 1, 0, 0)), Vec3(1, 1, 0))},
      {"pi - 1e-6 about x with translation", Se3(So3::exp(Vec3(kPi - 1e-6, 0, 0)), Vec3(0, 2, -1))},
  };
  auto g = rng(5);
  std::normal_distribution<double> n;
  for (int i = 0; i < kRandomDraws / 2; ++i)
    out.push_back({random_label("rigid motion", i),
                   Se3(So3::from_quat(random_unit_quat(g)), Vec3(n(g), n(g), n(g)))});
  return out;
}

}  // namespace skelpipe::samples
