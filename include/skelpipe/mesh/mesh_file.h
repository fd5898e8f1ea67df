// Posed meshes as files, built as an OpenMesh mesh and written through OpenMesh's IO, except the
// OBJ and OFF text, which mesh_file.cc prints from that mesh (OpenMesh 9.0's ASCII writers print
// floats). mesh/ is the only place that sees OpenMesh; nothing of it crosses this header.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "skelpipe/error.h"
#include "skelpipe/math/types.h"

namespace skelpipe {

// OBJ (ASCII, with vertex normals when given), PLY (binary little-endian, normals and the
// per-vertex error as float properties when given), OFF (ASCII), STL (binary: float32 facets, no
// shared vertices). ASCII numbers carry kMeshFileDigits significant digits (OpenMesh's default
// of 6 is 0.1 mm at 100 m, not enough for sub-millimetre work).
enum class MeshFormat { obj, ply, off, stl };
inline constexpr int kMeshFileDigits = 10;

std::string_view to_string(MeshFormat format);                  // "obj", ...
std::optional<MeshFormat> parse_mesh_format(std::string_view text);  // "obj", "ply", "off", "stl"

// One mesh to write: vertices, their normals (empty: none) and per-vertex error in metres (empty:
// none; PLY only, as property `error`), triangles as vertex index triples.
struct MeshFileData {
  std::span<const Vec3> positions;
  std::span<const Vec3> normals;
  std::span<const double> vertex_error;
  std::span<const std::uint32_t> triangles;
};

// What writing made of the data. OpenMesh keeps meshes manifold: a triangle that would make an
// edge or vertex complex (an edge of three triangles, two fans meeting in one vertex) gets copies
// of its three vertices appended after the others, so no triangle is lost and vertices
// [0, positions.size()) keep their numbers; degenerate triangles (a repeated index) are dropped.
struct MeshFileReport {
  std::size_t vertices = 0;            // in the file (STL: 3 per triangle)
  std::size_t triangles = 0;
  std::size_t vertices_duplicated = 0;
  std::size_t triangles_dropped = 0;
};

// The file's bytes. Errors when OpenMesh's writer fails, or an index is out of range.
Result<std::string> mesh_file_bytes(MeshFormat format, const MeshFileData& data, MeshFileReport* report = nullptr);

}  // namespace skelpipe
