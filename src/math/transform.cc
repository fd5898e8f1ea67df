#include "skelpipe/math/transform.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "skelpipe/math/so3.h"

namespace skelpipe {

Mat4 compose_trs(const Vec3& t, const Quat& r, const Vec3& s) {
  const Mat3 rm = to_matrix(r);
  Mat4 m(1.0);  // m[column][row]; last row stays (0, 0, 0, 1)
  for (int c = 0; c < 3; ++c)
    for (int row = 0; row < 3; ++row) m[c][row] = rm[c][row] * s[c];
  m[3][0] = t.x;
  m[3][1] = t.y;
  m[3][2] = t.z;
  return m;
}

Mat4 compose_trs(const Trs& trs) { return compose_trs(trs.translation, trs.rotation, trs.scale); }

std::optional<Trs> decompose_trs(const Mat4& m, double tolerance) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return std::nullopt;
  if (std::abs(m[0][3]) > tolerance || std::abs(m[1][3]) > tolerance ||
      std::abs(m[2][3]) > tolerance || std::abs(m[3][3] - 1.0) > tolerance)
    return std::nullopt;

  Vec3 axis[3];
  Vec3 scale(0.0);
  for (int c = 0; c < 3; ++c) {
    axis[c] = Vec3(m[c][0], m[c][1], m[c][2]);
    scale[c] = glm::length(axis[c]);
    if (!(scale[c] >= kMinDecomposableScale)) return std::nullopt;
    axis[c] /= scale[c];
  }
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      if (std::abs(glm::dot(axis[i], axis[j])) > tolerance) return std::nullopt;

  // A mirror: R S with det < 0 needs one negative scale; by our convention the x one.
  if (glm::dot(glm::cross(axis[0], axis[1]), axis[2]) < 0) {
    scale.x = -scale.x;
    axis[0] = -axis[0];
  }
  const Mat3 r(axis[0], axis[1], axis[2]);  // glm: constructor takes columns
  Trs out;
  out.translation = Vec3(m[3][0], m[3][1], m[3][2]);
  out.rotation = canonical(So3::from_matrix(r).quat());
  out.scale = scale;
  return out;
}

}  // namespace skelpipe
