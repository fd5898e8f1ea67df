#include "skelpipe/sample/sampler.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "skelpipe/math/slerp.h"

namespace skelpipe {

std::size_t find_key(std::span<const double> times, double t, std::size_t hint) {
  const std::size_t n = times.size();
  if (n < 2 || !(t > times[0])) return 0;
  if (t >= times[n - 1]) return n - 1;
  if (hint < n - 1 && times[hint] <= t) {
    if (t < times[hint + 1]) return hint;
    if (hint + 2 < n && t < times[hint + 2]) return hint + 1;
  }
  auto it = std::upper_bound(times.begin(), times.end(), t);
  return static_cast<std::size_t>(it - times.begin()) - 1;
}

namespace {

// Makes q unit length when it is not already (to the last bits): io/ stores keys unit, so this is
// a comparison for them, and a division only for quantised data or callers' own samplers.
void normalize(std::span<double> q) {
  const double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  if (std::abs(n2 - 1.0) <= 4 * std::numeric_limits<double>::epsilon() || !(n2 > 0)) return;
  const double inv = 1.0 / std::sqrt(n2);
  for (double& c : q) c *= inv;
}

Quat unit_quat(std::span<const double> v) {
  double q[4] = {v[0], v[1], v[2], v[3]};
  normalize(q);
  return Quat::xyzw(q[0], q[1], q[2], q[3]);
}

}  // namespace

void evaluate(const Sampler& s, bool rotation, double t, std::span<double> out, std::size_t* hint) {
  const std::size_t n = s.key_count();
  const auto c = static_cast<std::size_t>(s.components);
  if (n == 0) return;
  const std::size_t k = find_key(s.times, t, hint ? *hint : 0);
  if (hint) *hint = k;
  const bool cubic = s.interpolation == Interpolation::cubic_spline;
  // Clamped ends, STEP, and t exactly on a key: the key's own value (what every interpolation
  // gives at u = 0, without the slerp: resampling 120 Hz keys to 30 fps lands on a key every time).
  if (n == 1 || t <= s.times[0] || t >= s.times[n - 1] || s.interpolation == Interpolation::step ||
      t == s.times[k]) {
    // Copied element by element (std::copy becomes a libc memmove call per sample for three or
    // four doubles), and a rotation normalised on the way, in registers: storing it first and
    // reading the stores back stalls on store forwarding. Either was a fifth of `resample` on the
    // stress clip.
    const double* v = s.value(k).data();
    if (rotation) {
      double q[4] = {v[0], v[1], v[2], v[3]};
      normalize(q);
      out[0] = q[0], out[1] = q[1], out[2] = q[2], out[3] = q[3];
    } else {
      for (std::size_t i = 0; i < c; ++i) out[i] = v[i];
    }
    return;
  }
  const double t0 = s.times[k], t1 = s.times[k + 1];
  const double td = t1 - t0;
  const double u = (t - t0) / td;
  if (!cubic) {
    std::span<const double> a = s.value(k), b = s.value(k + 1);
    if (rotation) {
      Quat q = slerp(unit_quat(a), unit_quat(b), u);
      out[0] = q.x, out[1] = q.y, out[2] = q.z, out[3] = q.w;
      return;
    }
    for (std::size_t i = 0; i < c; ++i) out[i] = a[i] + u * (b[i] - a[i]);
    return;
  }
  const double* key0 = s.values.data() + k * 3 * c;
  cubic_segment(key0, key0 + 3 * c, c, td, u, rotation, out);
}

void cubic_segment(const double* key0, const double* key1, std::size_t components, double td,
                   double u, bool rotation, std::span<double> out) {
  // Appendix C, cubic Hermite spline: p(u) = (2u^3 - 3u^2 + 1) v_k + td (u^3 - 2u^2 + u) b_k
  //                                       + (-2u^3 + 3u^2) v_k+1 + td (u^3 - u^2) a_k+1,
  // keys stored as (in-tangent a, value v, out-tangent b).
  const std::size_t c = components;
  const double u2 = u * u, u3 = u2 * u;
  const double h00 = 2 * u3 - 3 * u2 + 1, h10 = td * (u3 - 2 * u2 + u);
  const double h01 = -2 * u3 + 3 * u2, h11 = td * (u3 - u2);
  for (std::size_t i = 0; i < c; ++i)
    out[i] = h00 * key0[c + i] + h10 * key0[2 * c + i] + h01 * key1[c + i] + h11 * key1[i];
  if (rotation) normalize(out);
}

}  // namespace skelpipe
