// TriMesh building and mesh files through OpenMesh's IO (mesh/mesh_file.h, mesh/trimesh.h).
#include "skelpipe/mesh/mesh_file.h"

#include <mutex>
#include <sstream>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include "mesh/trimesh.h"

namespace skelpipe {
namespace mesh {
namespace {

// Whether add_face(a, b, c) would succeed: OpenMesh refuses a face through a vertex that is not
// on the boundary (it is surrounded already) or along an edge whose halfedge in the face's
// direction has a face (the edge would have three faces, or the winding flips). Checking first
// keeps OpenMesh from printing "complex edge" for each such face.
bool can_add(const TriMesh& m, const std::array<TriMesh::VertexHandle, 3>& v) {
  for (int i = 0; i < 3; ++i) {
    if (!m.is_boundary(v[i]) && m.valence(v[i]) > 0) return false;
    const TriMesh::HalfedgeHandle h = m.find_halfedge(v[i], v[(i + 1) % 3]);
    if (h.is_valid() && !m.is_boundary(h)) return false;
  }
  return true;
}

// OBJ or OFF text of `m`, in the layout OpenMesh's writers use, numbers with kMeshFileDigits
// significant digits of the doubles. OpenMesh 9.0's OBJ and OFF writers print
// BaseExporter::point(), a Vec3f (the double path through pointd() came in a later release), so
// their 10 digits would be 7 good ones and float noise: 0.06 mm at 1 km, and 1e-7 relative
// anywhere. PLY and STL are float32 by their format here and stay with OpenMesh's writers.
std::string ascii_file(const TriMesh& m, MeshFormat format, bool normals) {
  std::ostringstream out;
  out.precision(kMeshFileDigits);
  const bool obj = format == MeshFormat::obj;
  if (obj) out << "# " << m.n_vertices() << " vertices, " << m.n_faces() << " faces\n";
  else out << "OFF\n" << m.n_vertices() << ' ' << m.n_faces() << " 0\n";
  for (const TriMesh::VertexHandle v : m.vertices()) {
    const TriMesh::Point& p = m.point(v);
    out << (obj ? "v " : "") << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
    if (obj && normals) {
      const TriMesh::Normal& n = m.normal(v);
      out << "vn " << n[0] << ' ' << n[1] << ' ' << n[2] << '\n';
    }
  }
  for (const TriMesh::FaceHandle f : m.faces()) {
    out << (obj ? "f" : "3");
    for (const TriMesh::VertexHandle v : m.fv_range(f)) {
      if (!obj) out << ' ' << v.idx();
      else if (normals) out << ' ' << v.idx() + 1 << "//" << v.idx() + 1;  // OBJ counts from 1
      else out << ' ' << v.idx() + 1;
    }
    out << '\n';
  }
  return std::move(out).str();
}

}  // namespace

TriMesh build_trimesh(std::span<const Vec3> positions, std::span<const Vec3> normals,
                      std::span<const std::uint32_t> triangles, const Influences* influences, BuildCounts& counts) {
  TriMesh m;
  const bool with_normals = !normals.empty();
  if (with_normals) m.request_vertex_normals();
  OpenMesh::VPropHandleT<SkinJoints> joints;
  OpenMesh::VPropHandleT<SkinWeights> weights;
  const bool skin = influences && influences->sets > 0;
  if (skin) {
    m.add_property(joints, kSkinJoints);
    m.add_property(weights, kSkinWeights);
  }
  m.reserve(positions.size(), positions.size() + triangles.size() / 2, triangles.size() / 3);
  auto add_vertex = [&](std::size_t i) {
    const Vec3& p = positions[i];
    const TriMesh::VertexHandle v = m.add_vertex(TriMesh::Point(p.x, p.y, p.z));
    if (with_normals) m.set_normal(v, TriMesh::Normal(normals[i].x, normals[i].y, normals[i].z));
    if (skin) {
      const std::size_t per = influences->per_vertex();
      SkinJoints& j = m.property(joints, v);
      SkinWeights& w = m.property(weights, v);
      j.resize(static_cast<std::size_t>(influences->sets));
      w.resize(j.size());
      for (std::size_t k = 0; k < per; ++k) {
        j[k / 4][k % 4] = influences->joints[i * per + k];
        w[k / 4][k % 4] = influences->weights[i * per + k];
      }
    }
    return v;
  };
  for (std::size_t i = 0; i < positions.size(); ++i) add_vertex(i);
  for (std::size_t t = 0; t + 2 < triangles.size(); t += 3) {
    const std::uint32_t a = triangles[t], b = triangles[t + 1], c = triangles[t + 2];
    if (a == b || b == c || a == c) {
      ++counts.triangles_dropped;
      continue;
    }
    std::array<TriMesh::VertexHandle, 3> v{m.vertex_handle(a), m.vertex_handle(b), m.vertex_handle(c)};
    if (!can_add(m, v) || !m.add_face(v[0], v[1], v[2]).is_valid()) {
      v = {add_vertex(a), add_vertex(b), add_vertex(c)};
      counts.copied_from.insert(counts.copied_from.end(), {a, b, c});
      m.add_face(v[0], v[1], v[2]);  // three fresh vertices always make a face
    }
  }
  return m;
}

}  // namespace mesh

std::string_view to_string(MeshFormat format) {
  switch (format) {
    case MeshFormat::obj: return "obj";
    case MeshFormat::ply: return "ply";
    case MeshFormat::off: return "off";
    case MeshFormat::stl: return "stl";
  }
  return "obj";
}

std::optional<MeshFormat> parse_mesh_format(std::string_view text) {
  for (MeshFormat f : {MeshFormat::obj, MeshFormat::ply, MeshFormat::off, MeshFormat::stl})
    if (text == to_string(f)) return f;
  return std::nullopt;
}

Result<std::string> mesh_file_bytes(MeshFormat format, const MeshFileData& data, MeshFileReport* report) {
  // OpenMesh's writers announce themselves on its log stream ("[OBJWriter] : write file"), which
  // is stdout; skelpipe's output is its own. Its error stream stays on.
  static std::once_flag quiet;
  std::call_once(quiet, [] {
    omlog().disable();
    omout().disable();
  });
  const std::size_t n = data.positions.size();
  if (!data.normals.empty() && data.normals.size() != n)
    return fail(data.normals.size(), " normals for ", n, " vertices");
  if (!data.vertex_error.empty() && data.vertex_error.size() != n)
    return fail(data.vertex_error.size(), " vertex errors for ", n, " vertices");
  for (std::size_t t = 0; t < data.triangles.size(); ++t)
    if (data.triangles[t] >= n)
      return fail("triangle ", t / 3, " names vertex ", data.triangles[t], " of ", n);
  mesh::BuildCounts counts;
  mesh::TriMesh m = mesh::build_trimesh(data.positions, data.normals, data.triangles, nullptr, counts);
  OpenMesh::IO::Options options;
  if (!data.normals.empty() && format != MeshFormat::off && format != MeshFormat::stl)
    options += OpenMesh::IO::Options::VertexNormal;
  OpenMesh::VPropHandleT<float> error;
  if (format == MeshFormat::ply || format == MeshFormat::stl) options += OpenMesh::IO::Options::Binary;
  if (format == MeshFormat::ply) {
    options += OpenMesh::IO::Options::LSB;
    if (!data.vertex_error.empty()) {
      m.add_property(error, "error");
      m.property(error).set_persistent(true);
      for (std::size_t v = 0; v < m.n_vertices(); ++v)
        m.property(error, m.vertex_handle(static_cast<unsigned>(v))) =
            static_cast<float>(data.vertex_error[v < n ? v : counts.copied_from[v - n]]);
      options += OpenMesh::IO::Options::Custom;
    }
  }
  std::ostringstream out;
  if (format == MeshFormat::obj || format == MeshFormat::off)
    out << mesh::ascii_file(m, format, options.check(OpenMesh::IO::Options::VertexNormal));
  else if (!OpenMesh::IO::write_mesh(m, out, std::string(".") + std::string(to_string(format)), options, kMeshFileDigits))
    return fail("OpenMesh could not write the ", to_string(format), " file");
  if (report) {
    report->vertices = format == MeshFormat::stl ? 3 * m.n_faces() : m.n_vertices();
    report->triangles = m.n_faces();
    report->vertices_duplicated = counts.copied_from.size();
    report->triangles_dropped = counts.triangles_dropped;
  }
  return std::move(out).str();
}

}  // namespace skelpipe
