// GoogleTest assertions for the math value types. Every one reports both values and the
// measured distance on failure.
//   EXPECT_ROT_NEAR(a, b, tol)    Quat or So3, the same rotation (q ~ -q):
//                                 min(|a - b|, |a + b|) <= tol
//   EXPECT_QUAT_NEAR(a, b, tol)   Quat, component-wise (sign matters)
//   EXPECT_VEC3_NEAR, EXPECT_MAT3_NEAR, EXPECT_MAT4_NEAR, EXPECT_TWIST_NEAR: max |component| <= tol
#pragma once

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "skelpipe/math/quat.h"
#include "skelpipe/math/se3.h"
#include "skelpipe/math/so3.h"
#include "skelpipe/math/types.h"

namespace skelpipe::test {

inline std::string describe(const Quat& q) {
  std::ostringstream s;
  s.precision(17);
  s << "xyzw(" << q.x << ", " << q.y << ", " << q.z << ", " << q.w << ")";
  return s.str();
}
inline std::string describe(const So3& r) { return describe(r.quat()); }
inline std::string describe(const Vec3& v) {
  std::ostringstream s;
  s.precision(17);
  s << "(" << v.x << ", " << v.y << ", " << v.z << ")";
  return s.str();
}
inline std::string describe(const Twist& xi) {
  return "Twist{v=" + describe(xi.v) + ", w=" + describe(xi.w) + "}";
}
template <int N>
std::string describe(const glm::mat<N, N, double>& m) {  // printed row by row
  std::ostringstream s;
  s.precision(17);
  s << "[";
  for (int r = 0; r < N; ++r) {
    s << (r ? "; " : "");
    for (int c = 0; c < N; ++c) s << (c ? " " : "") << m[c][r];
  }
  s << "]";
  return s.str();
}

inline double max_abs_diff(const Vec3& a, const Vec3& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)});
}
inline double max_abs_diff(const Quat& a, const Quat& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z),
                   std::abs(a.w - b.w)});
}
inline double max_abs_diff(const Twist& a, const Twist& b) {
  return std::max(max_abs_diff(a.v, b.v), max_abs_diff(a.w, b.w));
}
template <int N>
double max_abs_diff(const glm::mat<N, N, double>& a, const glm::mat<N, N, double>& b) {
  double d = 0;
  for (int c = 0; c < N; ++c)
    for (int r = 0; r < N; ++r) d = std::max(d, std::abs(a[c][r] - b[c][r]));
  return d;
}

// NaN never passes: !(d <= tol).
template <typename A, typename B>
::testing::AssertionResult Near(const char* ea, const char* eb, const char* etol, const A& a,
                                const B& b, double tol) {
  const double d = max_abs_diff(a, b);
  if (d <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << ea << " and " << eb << " differ by " << d << " (max |component|) > " << etol << " = "
         << tol << "\n  " << ea << " = " << describe(a) << "\n  " << eb << " = " << describe(b);
}

inline const Quat& as_quat(const Quat& q) { return q; }
inline const Quat& as_quat(const So3& r) { return r.quat(); }

template <typename A, typename B>
::testing::AssertionResult RotNear(const char* ea, const char* eb, const char* etol, const A& a,
                                   const B& b, double tol) {
  const Quat& qa = as_quat(a);
  const Quat& qb = as_quat(b);
  if (same_rotation(qa, qb, tol)) return ::testing::AssertionSuccess();
  auto dist = [](const Quat& p, const Quat& q) {
    return std::sqrt((p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y) +
                     (p.z - q.z) * (p.z - q.z) + (p.w - q.w) * (p.w - q.w));
  };
  return ::testing::AssertionFailure()
         << ea << " and " << eb << " are different rotations: min(|a - b|, |a + b|) = "
         << std::min(dist(qa, qb), dist(qa, -qb)) << " > " << etol << " = " << tol << "\n  "
         << ea << " = " << describe(qa) << "\n  " << eb << " = " << describe(qb);
}

}  // namespace skelpipe::test

#define EXPECT_ROT_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::skelpipe::test::RotNear, a, b, tol)
#define EXPECT_QUAT_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::skelpipe::test::Near, a, b, tol)
#define EXPECT_VEC3_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::skelpipe::test::Near, a, b, tol)
#define EXPECT_MAT3_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::skelpipe::test::Near, a, b, tol)
#define EXPECT_MAT4_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::skelpipe::test::Near, a, b, tol)
#define EXPECT_TWIST_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::skelpipe::test::Near, a, b, tol)
