#include "skelpipe/math/transform.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
#include <gtest/gtest.h>

#include "skelpipe/math/so3.h"
#include "support/math_matchers.h"
#include "support/math_samples.h"

namespace skelpipe {
namespace {

Mat4 translation_matrix(const Vec3& t) {
  Mat4 m(1.0);
  m[3] = Vec4(t, 1.0);
  return m;
}
Mat4 rotation_matrix(const Quat& q) { return Mat4(to_matrix(q)); }  // glm pads with identity
Mat4 scale_matrix(const Vec3& s) {
  Mat4 m(1.0);
  m[0][0] = s.x;
  m[1][1] = s.y;
  m[2][2] = s.z;
  return m;
}

std::vector<samples::Labeled<Trs>> trs_samples() {
  std::vector<samples::Labeled<Trs>> out;
  const Vec3 scales[] = {Vec3(1.0), Vec3(2, 0.5, 3), Vec3(-1, 1, 1), Vec3(-0.01, 100, 1),
                         Vec3(1e-3)};
  std::size_t n = 0;
  for (const auto& [label, r] : samples::rotations()) {
    const Vec3 s = scales[n % std::size(scales)];
    out.push_back({label + ", scale " + test::describe(s),
                   Trs{Vec3(0.5 * double(n), -1.0, 2.0), canonical(r.quat()), s}});
    ++n;
  }
  return out;
}

TEST(ComposeTrs, IsTTimesRTimesS) {
  for (const auto& [label, trs] : trs_samples()) {
    SCOPED_TRACE(label);
    const Mat4 expected = translation_matrix(trs.translation) * rotation_matrix(trs.rotation) *
                          scale_matrix(trs.scale);
    EXPECT_MAT4_NEAR(compose_trs(trs.translation, trs.rotation, trs.scale), expected, 1e-15);
    EXPECT_MAT4_NEAR(compose_trs(trs), expected, 1e-15);
  }
}

TEST(ComposeTrs, DefaultTrsIsIdentity) { EXPECT_MAT4_NEAR(compose_trs(Trs{}), Mat4(1.0), 0.0); }

TEST(DecomposeTrs, RoundTripsCompose) {
  for (const auto& [label, trs] : trs_samples()) {
    SCOPED_TRACE(label);
    const Mat4 m = compose_trs(trs);
    const std::optional<Trs> back = decompose_trs(m);
    ASSERT_TRUE(back.has_value());
    EXPECT_MAT4_NEAR(compose_trs(*back), m, 1e-13);
    EXPECT_VEC3_NEAR(back->translation, trs.translation, 0.0);
    EXPECT_GE(back->rotation.w, 0.0);
    if (trs.scale.x > 0) {  // no mirror: the factors themselves come back
      EXPECT_VEC3_NEAR(back->scale, trs.scale, 1e-13 * glm::length(trs.scale));
      EXPECT_ROT_NEAR(back->rotation, trs.rotation, 1e-13 / std::abs(trs.scale.x));
    }
  }
}

TEST(DecomposeTrs, PutsAMirrorIntoScaleX) {
  // A mirror in y (scale (1, -2, 3)) decomposes as scale (-1, 2, 3) with a different rotation.
  const Quat r = So3::exp(Vec3(0.2, -0.4, 0.9)).quat();
  const Mat4 m = compose_trs(Vec3(1, 2, 3), r, Vec3(1, -2, 3));
  const std::optional<Trs> back = decompose_trs(m);
  ASSERT_TRUE(back.has_value());
  EXPECT_VEC3_NEAR(back->scale, Vec3(-1, 2, 3), 1e-14);
  EXPECT_MAT4_NEAR(compose_trs(*back), m, 1e-14);
}

TEST(DecomposeTrs, AcceptsFloatPrecisionNoise) {
  Mat4 m = compose_trs(Vec3(1, 2, 3), So3::exp(Vec3(0.3, 0.2, 0.1)).quat(), Vec3(2, 2, 2));
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m[c][r] = static_cast<double>(static_cast<float>(m[c][r]));
  EXPECT_TRUE(decompose_trs(m).has_value());
}

TEST(DecomposeTrs, RejectsShear) {
  Mat4 m(1.0);
  m[1][0] = 0.5;  // x += 0.5 y
  EXPECT_FALSE(decompose_trs(m).has_value());
}

TEST(DecomposeTrs, RejectsScaleAlongANonBasisAxis) {
  // R S R^T with S non-uniform is symmetric, not T R S.
  const Mat4 r = rotation_matrix(So3::exp(Vec3(0, 0, 0.5)).quat());
  EXPECT_FALSE(decompose_trs(r * scale_matrix(Vec3(1, 3, 1)) * glm::transpose(r)).has_value());
}

TEST(DecomposeTrs, RejectsZeroScale) {
  EXPECT_FALSE(decompose_trs(scale_matrix(Vec3(1, 0, 1))).has_value());
  EXPECT_FALSE(decompose_trs(Mat4(0.0)).has_value());
}

TEST(DecomposeTrs, RejectsAProjectiveLastRow) {
  Mat4 m(1.0);
  m[0][3] = 0.1;  // last row (0.1 0 0 1)
  EXPECT_FALSE(decompose_trs(m).has_value());
  Mat4 w(1.0);
  w[3][3] = 2.0;
  EXPECT_FALSE(decompose_trs(w).has_value());
}

TEST(DecomposeTrs, RejectsNonFiniteEntries) {
  Mat4 m(1.0);
  m[3][0] = std::nan("");
  EXPECT_FALSE(decompose_trs(m).has_value());
}

}  // namespace
}  // namespace skelpipe
