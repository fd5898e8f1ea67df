// Linear blend and dual-quaternion skinning (mesh/skinning.h has the contract).
#include "skelpipe/mesh/skinning.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "skelpipe/math/so3.h"

namespace skelpipe {
namespace {

// The cofactor matrix of m: det(m) * inverse(m)^T, columns (c1 x c2, c2 x c0, c0 x c1). It turns
// normals as the inverse transpose does, up to the positive factor |det m| (the sign of det is in
// it), and needs no division.
Mat3 cofactor(const Mat3& m) { return Mat3(glm::cross(m[1], m[2]), glm::cross(m[2], m[0]), glm::cross(m[0], m[1])); }

Vec3 unit_or_zero(const Vec3& v) {
  const double n2 = glm::dot(v, v);
  return n2 > 0 ? v / std::sqrt(n2) : Vec3(0.0);
}

Quat scaled(const Quat& q, double s) { return Quat::xyzw(q.x * s, q.y * s, q.z * s, q.w * s); }
void add_to(Quat& acc, const Quat& q, double s) {
  acc.x += q.x * s, acc.y += q.y * s, acc.z += q.z * s, acc.w += q.w * s;
}

}  // namespace

void joint_matrices(std::span<const Mat4> model_T_joint, std::span<const Mat4> inverse_bind_matrices,
                    std::span<Mat4> out) {
  for (std::size_t j = 0; j < out.size(); ++j) out[j] = model_T_joint[j] * inverse_bind_matrices[j];
}

void skin_lbs(const SkinningJob& job) {
  const std::size_t per = 4 * static_cast<std::size_t>(job.sets);
  const bool normals = !job.out_normals.empty();
  for (std::size_t v = 0; v < job.positions.size(); ++v) {
    // The blended matrix's 3x3 part and translation, summed over the non-zero weights.
    Mat3 a(0.0);
    Vec3 t(0.0);
    for (std::size_t k = v * per; k < (v + 1) * per; ++k) {
      const double w = job.weights[k];
      if (w == 0) continue;
      const Mat4& m = job.matrices[job.joints[k]];
      a[0] += w * Vec3(m[0]), a[1] += w * Vec3(m[1]), a[2] += w * Vec3(m[2]);
      t += w * Vec3(m[3]);
    }
    job.out_positions[v] = a * job.positions[v] + t;
    if (normals) job.out_normals[v] = unit_or_zero(cofactor(a) * job.normals[v]);
  }
}

std::optional<std::size_t> prepare_dqs(std::span<const Mat4> matrices, std::vector<DqsJoint>& out) {
  out.resize(matrices.size());
  for (std::size_t j = 0; j < matrices.size(); ++j) {
    const Mat3 m(matrices[j]);
    const std::optional<Mat3> r = nearest_rotation(m);
    if (!r) return j;
    DqsJoint& d = out[j];
    d.real = quat_from_matrix(*r);
    const Vec3 t(matrices[j][3]);
    d.dual = scaled(Quat::xyzw(t.x, t.y, t.z, 0) * d.real, 0.5);
    d.stretch = glm::transpose(*r) * m;
  }
  return std::nullopt;
}

void skin_dqs(const SkinningJob& job, std::span<const DqsJoint> dqs) {
  const std::size_t per = 4 * static_cast<std::size_t>(job.sets);
  const bool normals = !job.out_normals.empty();
  for (std::size_t v = 0; v < job.positions.size(); ++v) {
    Quat br = Quat::xyzw(0, 0, 0, 0), bd = br;
    Mat3 s(0.0);
    double weight_sum = 0;
    const Quat* first = nullptr;
    for (std::size_t k = v * per; k < (v + 1) * per; ++k) {
      double w = job.weights[k];
      if (w == 0) continue;
      const DqsJoint& d = dqs[job.joints[k]];
      if (!first) first = &d.real;
      s += w * d.stretch;
      weight_sum += w;
      if (dot(d.real, *first) < 0) w = -w;  // the first influence's hemisphere
      add_to(br, d.real, w);
      add_to(bd, d.dual, w);
    }
    const double n = br.norm();
    if (!(n > 0)) {  // no influence: LBS's origin
      job.out_positions[v] = Vec3(0.0);
      if (normals) job.out_normals[v] = Vec3(0.0);
      continue;
    }
    // The normalisation below divides the rigid part by the blend's norm, which renormalises the
    // weights; the stretch blend must be divided by their sum alike, or weights that do not sum
    // to 1 (CesiumMan's sum to 0.18 at worst) would shrink a rigid rig's vertex towards the bind
    // origin before moving it: all S_i = I must give a rigid motion.
    if (weight_sum != 0) s = s * (1 / weight_sum);
    const Quat c0 = scaled(br, 1 / n), ce = scaled(bd, 1 / n);
    // Translation 2 (ce c0*)'s vector part: w0 ve - we v0 + v0 x ve (Kavan et al., section 3.4);
    // the part of ce along c0 that the normalisation leaves is dropped by that formula.
    const Quat tq = ce * c0.conjugate();
    const Vec3 t(2 * tq.x, 2 * tq.y, 2 * tq.z);
    job.out_positions[v] = rotate(c0, s * job.positions[v]) + t;
    if (normals) job.out_normals[v] = unit_or_zero(rotate(c0, cofactor(s) * job.normals[v]));
  }
}

}  // namespace skelpipe
