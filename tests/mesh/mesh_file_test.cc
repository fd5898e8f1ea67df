// mesh/mesh_file.h: every format read back with OpenMesh's own readers (same vertices, positions
// and triangles), ASCII digits enough for 1e-9 relative, non-manifold input kept whole with its
// copied vertices after the originals, PLY's per-vertex `error` property, and the refusals.
#include "skelpipe/mesh/mesh_file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <OpenMesh/Core/IO/MeshIO.hh>

#include "mesh/trimesh.h"

namespace skelpipe {
namespace {

using mesh::TriMesh;
using Triangles = std::vector<std::uint32_t>;

constexpr MeshFormat kFormats[] = {MeshFormat::obj, MeshFormat::ply, MeshFormat::off, MeshFormat::stl};

// A closed box, corners with coordinates no float holds exactly (and one far from the origin, where
// 6 digits would be 0.1 m off), and its 12 triangles, counter-clockwise seen from outside.
struct Box {
  std::vector<Vec3> positions, normals;
  Triangles triangles;
  Box() {
    const Vec3 lo(-0.123456789012, 1.000000123456, 1234.56789012), size(0.3141592653589, 0.2718281828459, 0.1414213562373);
    for (int i = 0; i < 8; ++i) {
      const Vec3 c((i & 1) ? 1.0 : 0.0, (i & 2) ? 1.0 : 0.0, (i & 4) ? 1.0 : 0.0);
      positions.push_back(lo + c * size);
      normals.push_back(glm::normalize(2.0 * c - 1.0));
    }
    triangles = {0, 2, 1, 1, 2, 3,   // z = lo
                 4, 5, 6, 5, 7, 6,   // z = hi
                 0, 1, 4, 1, 5, 4,   // y = lo
                 2, 6, 3, 3, 6, 7,   // y = hi
                 0, 4, 2, 2, 4, 6,   // x = lo
                 1, 3, 5, 3, 7, 5};  // x = hi
  }
  MeshFileData data() const {
    return {.positions = positions, .normals = normals, .vertex_error = {}, .triangles = triangles};
  }
};

// The bytes read with OpenMesh's reader for the format (the same IO manager skelpipe writes with).
TriMesh read_back(const std::string& bytes, MeshFormat format, bool normals = false) {
  TriMesh m;
  OpenMesh::IO::Options options;
  if (normals) {
    m.request_vertex_normals();
    options += OpenMesh::IO::Options::VertexNormal;
  }
  if (format == MeshFormat::ply || format == MeshFormat::stl) options += OpenMesh::IO::Options::Binary;
  std::istringstream in(bytes);
  const bool ok = OpenMesh::IO::read_mesh(m, in, "." + std::string(to_string(format)), options);
  EXPECT_TRUE(ok) << "OpenMesh cannot read the " << to_string(format) << " bytes";
  return m;
}

Vec3 point(const TriMesh& m, std::size_t v) {
  const TriMesh::Point& p = m.point(m.vertex_handle(static_cast<unsigned>(v)));
  return Vec3(p[0], p[1], p[2]);
}

Triangles faces(const TriMesh& m) {
  Triangles out;
  for (const auto f : m.faces())
    for (const auto v : m.fv_range(f)) out.push_back(static_cast<std::uint32_t>(v.idx()));
  return out;
}

// Triangles as a rotation-free canonical form (each starts at its smallest index): OpenMesh may
// start a face's vertex cycle anywhere, but the cycle's orientation is the winding.
Triangles canonical(const Triangles& t) {
  Triangles out;
  for (std::size_t i = 0; i + 2 < t.size(); i += 3) {
    std::size_t k = 0;
    for (std::size_t j = 1; j < 3; ++j)
      if (t[i + j] < t[i + k]) k = j;
    for (std::size_t j = 0; j < 3; ++j) out.push_back(t[i + (k + j) % 3]);
  }
  return out;
}

double relative(const Vec3& got, const Vec3& want) {
  return glm::length(got - want) / std::max(glm::length(want), 1e-300);
}

TEST(MeshFile, EveryFormatReadsBackWithOpenMesh) {
  const Box box;
  for (MeshFormat format : kFormats) {
    SCOPED_TRACE(to_string(format));
    MeshFileReport report;
    auto bytes = mesh_file_bytes(format, box.data(), &report);
    ASSERT_TRUE(bytes) << bytes.error().message();
    EXPECT_EQ(report.triangles, 12u);
    EXPECT_EQ(report.vertices, format == MeshFormat::stl ? 36u : 8u);
    EXPECT_EQ(report.vertices_duplicated, 0u);
    EXPECT_EQ(report.triangles_dropped, 0u);
    const TriMesh m = read_back(*bytes, format);
    ASSERT_EQ(m.n_faces(), 12u);
    // OpenMesh's STL reader merges the facets' equal corners back into shared vertices.
    ASSERT_EQ(m.n_vertices(), 8u);
    if (format != MeshFormat::stl) {
      // OpenMesh 9.0's readers hold float32 (the ASCII digits are checked below, parsed as doubles).
      for (std::size_t v = 0; v < 8; ++v) EXPECT_LE(relative(point(m, v), box.positions[v]), 1e-7) << v;
      EXPECT_EQ(canonical(faces(m)), canonical(box.triangles));
    } else {
      // No shared vertices in the file: match each corner to the nearest input vertex, then the
      // triangles by those matches.
      std::vector<std::uint32_t> to_input(m.n_vertices());
      for (std::size_t v = 0; v < m.n_vertices(); ++v) {
        std::size_t best = 0;
        for (std::size_t k = 1; k < 8; ++k)
          if (relative(point(m, v), box.positions[k]) < relative(point(m, v), box.positions[best])) best = k;
        EXPECT_LE(relative(point(m, v), box.positions[best]), 1e-7);
        to_input[v] = static_cast<std::uint32_t>(best);
      }
      Triangles mapped;
      for (std::uint32_t i : faces(m)) mapped.push_back(to_input[i]);
      Triangles got = canonical(mapped), want = canonical(box.triangles);
      auto sorted = [](Triangles t) {
        std::vector<std::array<std::uint32_t, 3>> tris;
        for (std::size_t i = 0; i < t.size(); i += 3) tris.push_back({t[i], t[i + 1], t[i + 2]});
        std::sort(tris.begin(), tris.end());
        return tris;
      };
      EXPECT_EQ(sorted(got), sorted(want));
    }
  }
}

// The vertex lines of an OBJ ("v x y z") or OFF (the lines after the counts) as doubles.
std::vector<Vec3> ascii_positions(const std::string& bytes, MeshFormat format) {
  std::istringstream in(bytes);
  std::string line;
  std::vector<Vec3> out;
  std::size_t vertices = 0, line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    std::istringstream words(line);
    if (format == MeshFormat::obj) {
      std::string tag;
      words >> tag;
      if (tag != "v") continue;
    } else if (line_number == 1) {
      EXPECT_EQ(line, "OFF");
      continue;
    } else if (line_number == 2) {
      words >> vertices;
      continue;
    } else if (out.size() == vertices) {
      break;
    }
    std::string x, y, z;
    words >> x >> y >> z;
    out.emplace_back(std::strtod(x.c_str(), nullptr), std::strtod(y.c_str(), nullptr), std::strtod(z.c_str(), nullptr));
  }
  return out;
}

// kMeshFileDigits significant digits of the doubles: 1e-9 relative, where float32 would be 1e-7.
TEST(MeshFile, AsciiFormatsCarryTenDigitsOfTheDoubles) {
  const Box box;
  for (MeshFormat format : {MeshFormat::obj, MeshFormat::off}) {
    SCOPED_TRACE(to_string(format));
    auto bytes = mesh_file_bytes(format, box.data());
    ASSERT_TRUE(bytes) << bytes.error().message();
    const std::vector<Vec3> got = ascii_positions(*bytes, format);
    ASSERT_EQ(got.size(), 8u);
    for (std::size_t v = 0; v < 8; ++v) EXPECT_LE(relative(got[v], box.positions[v]), 1e-9) << v;
    // 1234.56789012 with 10 significant digits, not OpenMesh's default 6 (1234.57) nor a float's.
    EXPECT_NE(bytes->find("1234.56789"), std::string::npos) << bytes->substr(0, 200);
  }
}

TEST(MeshFile, ObjCarriesTheNormals) {
  const Box box;
  auto bytes = mesh_file_bytes(MeshFormat::obj, box.data());
  ASSERT_TRUE(bytes) << bytes.error().message();
  const TriMesh m = read_back(*bytes, MeshFormat::obj, true);
  ASSERT_EQ(m.n_vertices(), 8u);
  for (std::size_t v = 0; v < 8; ++v) {
    const TriMesh::Normal& n = m.normal(m.vertex_handle(static_cast<unsigned>(v)));
    EXPECT_LE(relative(Vec3(n[0], n[1], n[2]), box.normals[v]), 1e-7) << v;
  }
  EXPECT_NE(bytes->find("vn 0.5773502692 0.5773502692 0.5773502692\n"), std::string::npos) << *bytes;
  EXPECT_NE(bytes->find("f 1//1 3//3 2//2\n"), std::string::npos) << *bytes;
}

TEST(MeshFile, PlyIsBinaryLittleEndianWithFloatNormals) {
  const Box box;
  auto bytes = mesh_file_bytes(MeshFormat::ply, box.data());
  ASSERT_TRUE(bytes) << bytes.error().message();
  const std::string header = bytes->substr(0, bytes->find("end_header\n"));
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos) << header;
  EXPECT_NE(header.find("element vertex 8"), std::string::npos) << header;
  EXPECT_NE(header.find("property float nx"), std::string::npos) << header;
  EXPECT_NE(header.find("element face 12"), std::string::npos) << header;
  EXPECT_EQ(header.find("property float error"), std::string::npos) << "no error given, none written";
  const TriMesh m = read_back(*bytes, MeshFormat::ply, true);
  for (std::size_t v = 0; v < 8; ++v) {
    const TriMesh::Normal& n = m.normal(m.vertex_handle(static_cast<unsigned>(v)));
    EXPECT_LE(relative(Vec3(n[0], n[1], n[2]), box.normals[v]), 1e-7) << v;
  }
}

TEST(MeshFile, StlIsBinaryFloatFacets) {
  const Box box;
  auto bytes = mesh_file_bytes(MeshFormat::stl, box.data());
  ASSERT_TRUE(bytes) << bytes.error().message();
  ASSERT_EQ(bytes->size(), 84u + 50u * 12u);  // 80-byte header, count, 50 bytes per facet
  std::uint32_t count = 0;
  std::memcpy(&count, bytes->data() + 80, 4);
  EXPECT_EQ(count, 12u);
}

// A fan of four triangles around vertex 0 closes it off (0 is not on the boundary), so a fifth
// triangle through 0 would make it a complex vertex; a third triangle on edge 5-6 would make a
// complex edge; a bow-tie (two triangles sharing vertex 9 only) OpenMesh can hold. Every triangle
// is in the file, the originals keep their numbers, and the copies follow, with their sources'
// positions.
struct NonManifold {
  std::vector<Vec3> positions;
  Triangles triangles;
  NonManifold() {
    positions = {Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(-1, 0, 0), Vec3(0, -1, 0),  // closed fan ...
                 Vec3(5, 0, 0), Vec3(6, 0, 0), Vec3(5.5, 1, 0), Vec3(5.5, -1, 0),               // ... an edge ...
                 Vec3(10, 0, 0), Vec3(11, 1, 0), Vec3(11, -1, 0), Vec3(9, 1, 0), Vec3(9, -1, 0),  // a bow-tie
                 Vec3(0, 0, -1), Vec3(5.5, 0, 1), Vec3(0.5, 0.5, -1)};
    triangles = {0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1,  // vertex 0 surrounded; the fan's rim is open
                 1, 4, 14,                            // (the rim's other side: 0 stays interior)
                 0, 14, 16,                           // through the interior vertex 0: copied
                 5, 6, 7, 6, 5, 8,                    // edge 5-6 with two triangles
                 5, 6, 15,                            // ... and a third: copied
                 9, 10, 11, 9, 12, 13,                // bow-tie at 9
                 7, 7, 6};                            // degenerate: dropped
  }
};

TEST(MeshFile, NonManifoldInputKeepsEveryTriangleWithCopiedVerticesAfterTheOriginals) {
  const NonManifold nm;
  MeshFileReport report;
  ::testing::internal::CaptureStderr();
  auto bytes = mesh_file_bytes(MeshFormat::obj, {.positions = nm.positions, .normals = {}, .vertex_error = {},
                                                 .triangles = nm.triangles},
                               &report);
  // OpenMesh's add_face prints "complex edge/vertex" for each face it refuses; none is tried.
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  ASSERT_TRUE(bytes) << bytes.error().message();
  const std::size_t n = nm.positions.size(), kept = nm.triangles.size() / 3 - 1;
  EXPECT_EQ(report.triangles_dropped, 1u);
  EXPECT_EQ(report.triangles, kept);
  EXPECT_EQ(report.vertices, n + report.vertices_duplicated);
  // The triangle through vertex 0 and the third on edge 5-6; the bow-tie OpenMesh holds as it is.
  EXPECT_EQ(report.vertices_duplicated, 6u);
  const TriMesh m = read_back(*bytes, MeshFormat::obj);
  ASSERT_EQ(m.n_vertices(), report.vertices);
  ASSERT_EQ(m.n_faces(), kept);
  for (std::size_t v = 0; v < n; ++v) EXPECT_LE(glm::length(point(m, v) - nm.positions[v]), 1e-12) << v;
  // Each triangle of the input is a face of the file with the same corner positions in the same
  // cyclic order, whichever vertices (originals or copies) it uses.
  auto key = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
    std::vector<std::array<double, 3>> corners = {{a.x, a.y, a.z}, {b.x, b.y, b.z}, {c.x, c.y, c.z}};
    std::rotate(corners.begin(), std::min_element(corners.begin(), corners.end()), corners.end());
    return corners;
  };
  std::map<std::vector<std::array<double, 3>>, int> in_file;
  const Triangles f = faces(m);
  for (std::size_t i = 0; i < f.size(); i += 3) ++in_file[key(point(m, f[i]), point(m, f[i + 1]), point(m, f[i + 2]))];
  for (std::size_t t = 0; t + 2 < nm.triangles.size(); t += 3) {
    const std::uint32_t a = nm.triangles[t], b = nm.triangles[t + 1], c = nm.triangles[t + 2];
    if (a == b || b == c || a == c) continue;
    EXPECT_EQ(in_file[key(nm.positions[a], nm.positions[b], nm.positions[c])], 1) << "triangle " << t / 3;
  }
  // The copies are vertices n, n+1, ... and each sits on an original.
  for (std::size_t v = n; v < m.n_vertices(); ++v) {
    bool found = false;
    for (std::size_t k = 0; k < n; ++k) found = found || glm::length(point(m, v) - nm.positions[k]) < 1e-12;
    EXPECT_TRUE(found) << "vertex " << v << " copies no original";
  }
}

// The binary PLY's vertex records as the header lays them out: every property is a float here.
struct PlyVertices {
  std::vector<std::string> properties;
  std::vector<std::vector<float>> rows;
};

PlyVertices parse_ply_vertices(const std::string& bytes) {
  PlyVertices out;
  const std::size_t end = bytes.find("end_header\n");
  std::istringstream header(bytes.substr(0, end));
  std::string line;
  std::size_t count = 0;
  bool in_vertex = false;
  while (std::getline(header, line)) {
    std::istringstream words(line);
    std::string w, type, name;
    words >> w;
    if (w == "element") {
      words >> name >> count;
      in_vertex = name == "vertex";
      if (in_vertex) out.rows.resize(count);
    } else if (w == "property" && in_vertex) {
      words >> type >> name;
      EXPECT_EQ(type, "float") << line;
      out.properties.push_back(name);
    }
  }
  const char* p = bytes.data() + end + std::strlen("end_header\n");
  for (auto& row : out.rows) {
    row.resize(out.properties.size());
    std::memcpy(row.data(), p, 4 * row.size());
    p += 4 * row.size();
  }
  return out;
}

TEST(MeshFile, PlyCarriesTheVertexErrorAsAFloatPropertyCopiesIncluded) {
  const NonManifold nm;
  std::vector<double> error;
  for (std::size_t v = 0; v < nm.positions.size(); ++v) error.push_back(1e-4 * static_cast<double>(v + 1));
  MeshFileReport report;
  auto bytes = mesh_file_bytes(MeshFormat::ply, {.positions = nm.positions, .normals = {}, .vertex_error = error,
                                                 .triangles = nm.triangles},
                               &report);
  ASSERT_TRUE(bytes) << bytes.error().message();
  const std::string header = bytes->substr(0, bytes->find("end_header\n"));
  EXPECT_NE(header.find("property float error"), std::string::npos) << header;
  const PlyVertices ply = parse_ply_vertices(*bytes);
  ASSERT_EQ(ply.rows.size(), report.vertices);
  ASSERT_GT(report.vertices_duplicated, 0u);
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(ply.properties.begin(), ply.properties.end(), name) - ply.properties.begin());
  };
  const std::size_t x = column("x"), y = column("y"), z = column("z"), e = column("error");
  ASSERT_LT(e, ply.properties.size());
  for (std::size_t v = 0; v < ply.rows.size(); ++v) {
    SCOPED_TRACE(v);
    const Vec3 p(ply.rows[v][x], ply.rows[v][y], ply.rows[v][z]);
    // A copy carries its source's error: the original at the same position.
    std::size_t source = v;
    if (v >= nm.positions.size())
      for (std::size_t k = 0; k < nm.positions.size(); ++k)
        if (glm::length(p - nm.positions[k]) < 1e-6) source = k;
    ASSERT_LT(source, nm.positions.size());
    EXPECT_LE(glm::length(p - nm.positions[source]), 1e-6);
    EXPECT_EQ(ply.rows[v][e], static_cast<float>(error[source]));
  }
}

TEST(MeshFile, OtherFormatsIgnoreTheVertexError) {
  const Box box;
  const std::vector<double> error(8, 0.5);
  MeshFileData data = box.data();
  data.vertex_error = error;
  for (MeshFormat format : {MeshFormat::obj, MeshFormat::off, MeshFormat::stl}) {
    auto with = mesh_file_bytes(format, data), without = mesh_file_bytes(format, box.data());
    ASSERT_TRUE(with && without);
    EXPECT_EQ(*with, *without) << to_string(format);
  }
}

TEST(MeshFileErrors, AnIndexOutOfRange) {
  const Box box;
  Triangles bad = box.triangles;
  bad[4] = 8;
  auto bytes = mesh_file_bytes(MeshFormat::obj, {.positions = box.positions, .normals = {}, .vertex_error = {},
                                                 .triangles = bad});
  ASSERT_FALSE(bytes);
  EXPECT_NE(bytes.error().message().find("triangle 1 names vertex 8 of 8"), std::string::npos)
      << bytes.error().message();
}

TEST(MeshFileErrors, SizesThatDoNotMatchThePositions) {
  const Box box;
  const std::vector<Vec3> normals(7, Vec3(0, 0, 1));
  auto a = mesh_file_bytes(MeshFormat::obj, {.positions = box.positions, .normals = normals, .vertex_error = {},
                                             .triangles = box.triangles});
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message().find("7 normals for 8 vertices"), std::string::npos) << a.error().message();
  const std::vector<double> error(9, 0.0);
  auto b = mesh_file_bytes(MeshFormat::ply, {.positions = box.positions, .normals = {}, .vertex_error = error,
                                             .triangles = box.triangles});
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message().find("9 vertex errors for 8 vertices"), std::string::npos) << b.error().message();
}

TEST(MeshFormatNames, RoundTrip) {
  for (MeshFormat format : kFormats) EXPECT_EQ(parse_mesh_format(to_string(format)), format);
  EXPECT_EQ(parse_mesh_format("OBJ"), std::nullopt);
  EXPECT_EQ(parse_mesh_format("gltf"), std::nullopt);
}

}  // namespace
}  // namespace skelpipe
