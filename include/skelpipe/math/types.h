// Vector and matrix types: GLM in double precision. Conventions are in math/conventions.h.
#pragma once

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

namespace skelpipe {
using Vec3 = glm::dvec3;
using Vec4 = glm::dvec4;
using Mat3 = glm::dmat3;  // column-major: m[c][r]
using Mat4 = glm::dmat4;  // column-major: m[c][r]
}  // namespace skelpipe
