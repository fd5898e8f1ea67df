// io/mesh_reader.h: a skinned document built in the test (strip and fan primitives, two influence
// sets, normalized byte weights, a sparse POSITION, a strided NORMAL, KHR_mesh_quantization) read
// to known values, its errors one rule at a time, and every skinned asset of the corpus against
// the counts its own JSON gives.
#include "skelpipe/io/mesh_reader.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "skelpipe/io/gltf_reader.h"

#include "support/corpus.h"
#include "support/gltf_builder.h"
#include "support/temp_dir.h"

namespace skelpipe::io {
namespace {

using nlohmann::json;
using skelpipe::testing::GltfBuilder;
using skelpipe::testing::TempDir;

using Triangles = std::vector<std::uint32_t>;

// The document. Nodes: 0 "hip" -> 1 "knee" (skin 0's joints, in that order); 2 "body" draws mesh 0
// with skin 0; 3 "statue" draws mesh 0 without a skin (not a skinned mesh).
// Mesh 0:
//   primitive 0, TRIANGLES, indexed (UNSIGNED_SHORT 0 1 2, 2 1 3), 4 vertices:
//     POSITION sparse: the base view holds (9, 9, 9) at vertices 1 and 3, which the sparse values
//       replace by (1, 0, 0) and (1, 1, 0);
//     NORMAL in a view with byteStride 16 (a padding float of 99 after each normal);
//     JOINTS_0 UNSIGNED_BYTE + WEIGHTS_0 UNSIGNED_BYTE normalized, JOINTS_1 UNSIGNED_SHORT +
//     WEIGHTS_1 FLOAT;
//   primitive 1, TRIANGLE_STRIP, indices 0 1 2 3 3 4 5 (a repeated index: two degenerate
//     triangles), 6 vertices;
//   primitive 2, TRIANGLE_FAN, not indexed, 5 vertices;
//   primitive 3, POINTS, 2 vertices: read, no triangles.
struct Doc {
  GltfBuilder g;
  int positions = 0, normals = 0, joints0 = 0, weights0 = 0, joints1 = 0, weights1 = 0, indices = 0;
  int strip_indices = 0, strip_joints = 0;

  Doc() {
    const int ibm = g.add_floats({1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1,
                                  1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.5f, 0, 1},
                                 "MAT4");
    positions = g.add_floats({0, 0, 0, 9, 9, 9, 0, 1, 0, 9, 9, 9}, "VEC3");
    const int sparse_indices = g.add_integers({1, 3}, 5123, "SCALAR");
    const int sparse_values = g.add_floats({1, 0, 0, 1, 1, 0}, "VEC3");
    normals = g.add_floats({0, 0, 1, 99, 0, 1, 0, 99, 1, 0, 0, 99, 0, 0, -1, 99}, "VEC4");
    joints0 = g.add_integers({0, 1, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0}, 5121, "VEC4");
    weights0 = g.add_integers({255, 0, 0, 0, 128, 127, 0, 0, 51, 0, 0, 0, 0, 0, 0, 0}, 5121, "VEC4", true);
    joints1 = g.add_integers({0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0}, 5123, "VEC4");
    weights1 = g.add_floats({0, 0, 0, 0, 0, 0, 0, 0, 0.8f, 0, 0, 0, 0.25f, 0.75f, 0, 0}, "VEC4");
    indices = g.add_integers({0, 1, 2, 2, 1, 3}, 5123, "SCALAR");

    const int strip_positions = g.add_floats({0, 1, 0, 0, 0, 0, 1, 1, 0, 1, 0, 0, 2, 1, 0, 2, 0, 0}, "VEC3");
    strip_joints = g.add_integers(std::vector<std::int64_t>(24, 1), 5121, "VEC4");
    const int strip_weights = g.add_floats(std::vector<float>(24, 0.25f), "VEC4");
    strip_indices = g.add_integers({0, 1, 2, 3, 3, 4, 5}, 5121, "SCALAR");
    const int fan_positions = g.add_floats({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, -1, 1, 0}, "VEC3");
    const int fan_joints = g.add_integers(std::vector<std::int64_t>(20, 0), 5121, "VEC4");
    const int fan_weights = g.add_floats(std::vector<float>(20, 0.25f), "VEC4");
    const int point_positions = g.add_floats({5, 5, 5, 6, 6, 6}, "VEC3");
    const int point_joints = g.add_integers(std::vector<std::int64_t>(8, 0), 5121, "VEC4");
    const int point_weights = g.add_floats({1, 0, 0, 0, 1, 0, 0, 0}, "VEC4");

    json& d = g.doc;
    // Sparse POSITION: the two extra accessors only lent their bufferViews.
    accessor(positions)["sparse"] = {
        {"count", 2},
        {"indices", {{"bufferView", accessor(sparse_indices)["bufferView"]}, {"componentType", 5123}}},
        {"values", {{"bufferView", accessor(sparse_values)["bufferView"]}}}};
    accessor(positions)["min"] = {0, 0, 0};
    accessor(positions)["max"] = {1, 1, 0};
    // Strided NORMAL: VEC3 elements 16 bytes apart.
    accessor(normals)["type"] = "VEC3";
    accessor(normals)["count"] = 4;
    d["bufferViews"][accessor(normals)["bufferView"].get<std::size_t>()]["byteStride"] = 16;

    d["scene"] = 0;
    d["scenes"] = {{{"nodes", {0, 2, 3}}}};
    d["nodes"] = {
        {{"name", "hip"}, {"children", {1}}, {"translation", {0, 1, 0}}},
        {{"name", "knee"}, {"translation", {0, -0.5, 0}}},
        {{"name", "body"}, {"mesh", 0}, {"skin", 0}},
        {{"name", "statue"}, {"mesh", 0}, {"translation", {3, 0, 0}}},
    };
    d["skins"] = {{{"name", "rig"}, {"joints", {0, 1}}, {"inverseBindMatrices", ibm}}};
    d["meshes"] = {
        {{"name", "body"},
         {"primitives",
          {{{"attributes",
             {{"POSITION", positions},
              {"NORMAL", normals},
              {"JOINTS_0", joints0},
              {"WEIGHTS_0", weights0},
              {"JOINTS_1", joints1},
              {"WEIGHTS_1", weights1}}},
            {"indices", indices}},
           {{"attributes", {{"POSITION", strip_positions}, {"JOINTS_0", strip_joints}, {"WEIGHTS_0", strip_weights}}},
            {"indices", strip_indices},
            {"mode", 5}},
           {{"attributes", {{"POSITION", fan_positions}, {"JOINTS_0", fan_joints}, {"WEIGHTS_0", fan_weights}}},
            {"mode", 6}},
           {{"attributes", {{"POSITION", point_positions}, {"JOINTS_0", point_joints}, {"WEIGHTS_0", point_weights}}},
            {"mode", 0}}}}}};
  }
  json& accessor(int i) { return g.doc["accessors"][static_cast<std::size_t>(i)]; }
  json& primitive(int p) { return g.doc["meshes"][0]["primitives"][static_cast<std::size_t>(p)]; }
};

// The document written to a temporary file and read; the asset must load.
Result<std::vector<SkinnedMesh>> read(const GltfBuilder& g, std::string* file = nullptr) {
  TempDir dir;
  const std::filesystem::path path = g.write(dir / "rig.gltf");
  if (file) *file = path.string();
  auto asset = read_gltf(path);
  EXPECT_TRUE(asset) << asset.error().message();
  if (!asset) return fail("the asset did not load");
  return read_skinned_meshes(*asset);
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

void expect_error(const GltfBuilder& g, const std::vector<std::string>& parts) {
  std::string file;
  auto meshes = read(g, &file);
  ASSERT_FALSE(meshes) << "read a broken document";
  const std::string message = meshes.error().message();
  EXPECT_TRUE(contains(message, file)) << "the file is not named: " << message;
  for (const std::string& part : parts) EXPECT_TRUE(contains(message, part)) << "\"" << part << "\" not in: " << message;
}

TEST(MeshReader, ReadsOneSkinnedMeshPerSkinnedNode) {
  Doc doc;
  auto meshes = read(doc.g);
  ASSERT_TRUE(meshes) << meshes.error().message();
  ASSERT_EQ(meshes->size(), 1u);  // "statue" has no skin
  const SkinnedMesh& m = (*meshes)[0];
  EXPECT_EQ(m.node.value, 2);
  EXPECT_EQ(m.skin, 0);
  EXPECT_EQ(m.mesh, 0);
  ASSERT_EQ(m.primitives.size(), 4u);
  for (int p = 0; p < 4; ++p) {
    EXPECT_EQ(m.primitives[static_cast<std::size_t>(p)].mesh, 0);
    EXPECT_EQ(m.primitives[static_cast<std::size_t>(p)].primitive, p);
  }
  EXPECT_EQ(m.vertex_count(), 4u + 6u + 5u + 2u);
}

TEST(MeshReader, AppliesSparsePositionsAndReadsStridedNormals) {
  Doc doc;
  auto meshes = read(doc.g);
  ASSERT_TRUE(meshes) << meshes.error().message();
  const MeshPrimitive& p = (*meshes)[0].primitives[0];
  EXPECT_EQ(p.positions, (std::vector<Vec3>{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0)}));
  EXPECT_EQ(p.normals, (std::vector<Vec3>{Vec3(0, 0, 1), Vec3(0, 1, 0), Vec3(1, 0, 0), Vec3(0, 0, -1)}));
  EXPECT_EQ(p.triangles, (Triangles{0, 1, 2, 2, 1, 3}));
  EXPECT_TRUE((*meshes)[0].primitives[1].normals.empty());
}

TEST(MeshReader, ReadsBothInfluenceSetsAndDecodesNormalizedByteWeights) {
  Doc doc;
  auto meshes = read(doc.g);
  ASSERT_TRUE(meshes) << meshes.error().message();
  const Influences& inf = (*meshes)[0].primitives[0].influences;
  ASSERT_EQ(inf.sets, 2);
  ASSERT_EQ(inf.per_vertex(), 8u);
  EXPECT_EQ(inf.joints, (std::vector<std::uint16_t>{0, 1, 0, 0, 0, 0, 0, 0,  //
                                                    1, 0, 0, 0, 0, 0, 0, 0,  //
                                                    0, 1, 0, 0, 1, 0, 0, 0,  //
                                                    1, 0, 0, 0, 0, 1, 0, 0}));
  const std::vector<double> want = {1, 0, 0, 0, 0, 0, 0, 0,                      //
                                    128 / 255.0, 127 / 255.0, 0, 0, 0, 0, 0, 0,  //
                                    0.2, 0, 0, 0, double(0.8f), 0, 0, 0,         //
                                    0, 0, 0, 0, 0.25, 0.75, 0, 0};
  ASSERT_EQ(inf.weights.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(inf.weights[i], want[i], 1e-15) << i;
  EXPECT_EQ((*meshes)[0].primitives[1].influences.sets, 1);
}

// glTF 2.0 3.7.2.1: strip triangle i is (v_i, v_{i+1+i%2}, v_{i+2-i%2}), fan triangle i is
// (v_{i+1}, v_{i+2}, v_0); triangles with a repeated vertex (a strip's stitches) are dropped.
TEST(MeshReader, TurnsStripsAndFansIntoTrianglesWithGltfsWinding) {
  Doc doc;
  auto meshes = read(doc.g);
  ASSERT_TRUE(meshes) << meshes.error().message();
  const SkinnedMesh& m = (*meshes)[0];
  // Strip indices 0 1 2 3 3 4 5: i = 0 (0 1 2), 1 (1 3 2), 2 (2 3 3) and 3 (3 4 3) dropped, 4 (3 4 5).
  EXPECT_EQ(m.primitives[1].triangles, (Triangles{0, 1, 2, 1, 3, 2, 3, 4, 5}));
  // The strip's first two triangles face +Z (counter-clockwise seen from +Z), as their vertices lie.
  for (std::size_t t = 0; t < 2; ++t) {
    const auto& v = m.primitives[1].positions;
    const Triangles& tri = m.primitives[1].triangles;
    const Vec3 a = v[tri[3 * t]], b = v[tri[3 * t + 1]], c = v[tri[3 * t + 2]];
    EXPECT_GT((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x), 0) << "strip triangle " << t;
  }
  EXPECT_EQ(m.primitives[2].triangles, (Triangles{1, 2, 0, 2, 3, 0, 3, 4, 0}));
  EXPECT_TRUE(m.primitives[3].triangles.empty());
  EXPECT_EQ(m.primitives[3].vertex_count(), 2u);
}

TEST(MeshReader, LeavesOutAPrimitiveWithoutPosition) {
  Doc doc;
  doc.primitive(3)["attributes"].erase("POSITION");
  doc.primitive(3)["attributes"].erase("JOINTS_0");
  doc.primitive(3)["attributes"].erase("WEIGHTS_0");
  auto meshes = read(doc.g);
  ASSERT_TRUE(meshes) << meshes.error().message();
  ASSERT_EQ((*meshes)[0].primitives.size(), 3u);
}

TEST(MeshReader, CountsMorphTargets) {
  Doc doc;
  const int offsets = doc.g.add_floats({0, 0, 1, 0, 0, 1}, "VEC3");
  doc.primitive(3)["targets"] = {{{"POSITION", offsets}}};
  auto meshes = read(doc.g);
  ASSERT_TRUE(meshes) << meshes.error().message();
  EXPECT_EQ((*meshes)[0].primitives[3].morph_targets, 1);
  EXPECT_EQ((*meshes)[0].primitives[3].positions[0], Vec3(5, 5, 5));  // the base mesh
}

TEST(MeshReader, AnAssetBuiltInCodeHasNoMeshes) {
  Asset asset;
  auto meshes = read_skinned_meshes(asset);
  ASSERT_TRUE(meshes);
  EXPECT_TRUE(meshes->empty());
}

// KHR_mesh_quantization: integer positions (here unnormalized shorts, as gltfpack writes them)
// and normalized byte normals; refused without the extension.
TEST(MeshReader, ReadsQuantizedPositionsAndNormalsOnlyWithKhrMeshQuantization) {
  Doc doc;
  const int q_positions = doc.g.add_integers({0, 0, 0, 100, 0, 0, 0, -200, 0, 3, 4, 5}, 5122, "VEC3");
  const int q_normals = doc.g.add_integers({0, 0, 127, 0, -127, 0, 127, 0, 0, 0, 0, -127}, 5120, "VEC3", true);
  doc.primitive(0)["attributes"]["POSITION"] = q_positions;
  doc.primitive(0)["attributes"]["NORMAL"] = q_normals;
  expect_error(doc.g, {"meshes[0].primitives[0].attributes.POSITION (accessors[" + std::to_string(q_positions) + "])",
                       "SHORT"});
  doc.g.doc["extensionsUsed"] = {"KHR_mesh_quantization"};
  doc.g.doc["extensionsRequired"] = {"KHR_mesh_quantization"};
  auto meshes = read(doc.g);
  ASSERT_TRUE(meshes) << meshes.error().message();
  const MeshPrimitive& p = (*meshes)[0].primitives[0];
  EXPECT_EQ(p.positions, (std::vector<Vec3>{Vec3(0, 0, 0), Vec3(100, 0, 0), Vec3(0, -200, 0), Vec3(3, 4, 5)}));
  EXPECT_EQ(p.normals, (std::vector<Vec3>{Vec3(0, 0, 1), Vec3(0, -1, 0), Vec3(1, 0, 0), Vec3(0, 0, -1)}));
  // An integer normal must be normalized, even with the extension.
  doc.accessor(q_normals).erase("normalized");
  expect_error(doc.g, {"attributes.NORMAL (accessors[" + std::to_string(q_normals) + "])", "normalized"});
}

TEST(MeshReaderErrors, AJointPastTheSkinNamesAccessorVertexJointCountAndNode) {
  Doc doc;
  doc.g.set(doc.joints0, 4 * 2 + 1, 2);  // vertex 2, second slot: joint 2 of a 2-joint skin
  expect_error(doc.g, {"meshes[0].primitives[0].attributes.JOINTS_0 (accessors[" + std::to_string(doc.joints0) + "])",
                       "vertex 2", "joint 2", "skins[0] has 2 joints", "nodes[2] \"body\""});
}

TEST(MeshReaderErrors, AJointPastTheSkinInTheSecondSetIsNamedToo) {
  Doc doc;
  doc.g.set(doc.joints1, 4 * 3 + 1, 7);
  expect_error(doc.g, {"attributes.JOINTS_1 (accessors[" + std::to_string(doc.joints1) + "])", "vertex 3", "joint 7",
                       "skins[0] has 2 joints"});
}

TEST(MeshReaderErrors, JointsWithoutWeights) {
  Doc doc;
  doc.primitive(0)["attributes"].erase("WEIGHTS_0");
  expect_error(doc.g, {"meshes[0].primitives[0].attributes", "JOINTS_0 without WEIGHTS_0"});
}

TEST(MeshReaderErrors, ASkinnedPrimitiveWithoutJointsNamesTheSkinAndNode) {
  // Posed by the formula, its vertices would all sit at the origin.
  Doc doc;
  doc.primitive(3)["attributes"].erase("JOINTS_0");
  doc.primitive(3)["attributes"].erase("WEIGHTS_0");
  expect_error(doc.g, {"meshes[0].primitives[3]: no JOINTS_0 / WEIGHTS_0", "skins[0] has 2 joints",
                       "nodes[2] \"body\" draws it"});
}

TEST(MeshReaderErrors, AnIndexPastTheVertices) {
  Doc doc;
  doc.g.set(doc.indices, 4, 4);  // index 4 of a 4-vertex primitive
  expect_error(doc.g, {"meshes[0].primitives[0].indices (accessors[" + std::to_string(doc.indices) + "])", "index 4 is 4",
                       "POSITION has 4 vertices"});
  Doc strip;
  strip.g.set(strip.strip_indices, 6, 6);
  expect_error(strip.g, {"meshes[0].primitives[1].indices", "index 6 is 6", "POSITION has 6 vertices"});
}

TEST(MeshReaderErrors, IntegerWeightsThatAreNotNormalized) {
  Doc doc;
  doc.accessor(doc.weights0).erase("normalized");
  expect_error(doc.g, {"attributes.WEIGHTS_0 (accessors[" + std::to_string(doc.weights0) + "])",
                       "integer weights must be normalized"});
}

TEST(MeshReaderErrors, NormalizedJointIndices) {
  Doc doc;
  doc.accessor(doc.joints0)["normalized"] = true;
  expect_error(doc.g, {"attributes.JOINTS_0", "must not be normalized"});
}

TEST(MeshReaderErrors, AnAttributeWhoseCountDiffersFromPosition) {
  Doc doc;
  doc.primitive(1)["attributes"]["JOINTS_0"] = doc.joints0;  // 4 elements for 6 vertices
  expect_error(doc.g, {"meshes[0].primitives[1].attributes.JOINTS_0", "4 elements, POSITION has 6"});
}

TEST(MeshReaderErrors, WeightsOfTheWrongType) {
  Doc doc;
  doc.primitive(1)["attributes"]["WEIGHTS_0"] = doc.strip_joints;  // UNSIGNED_BYTE VEC4, not normalized
  expect_error(doc.g, {"meshes[0].primitives[1].attributes.WEIGHTS_0", "integer weights must be normalized"});
  doc.primitive(1)["attributes"]["WEIGHTS_0"] = doc.strip_indices;  // SCALAR
  expect_error(doc.g, {"meshes[0].primitives[1].attributes.WEIGHTS_0", "1 components"});
}

// ---- the corpus ----------------------------------------------------------------------------

// The JSON of a .gltf or .glb file (glTF 2.0 section 4.4: the first chunk of a GLB).
json file_json(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.compare(0, 4, "glTF") != 0) return json::parse(bytes);
  std::uint32_t length = 0;
  std::memcpy(&length, bytes.data() + 12, 4);
  return json::parse(bytes.substr(20, length));
}

// The skinned assets of the corpus: those with a node that has both a mesh and a skin.
TEST(MeshReaderCorpus, EverySkinnedAssetMatchesItsJson) {
  int skinned_assets = 0;
  for (const json& entry : skelpipe::testing::corpus_manifest()["assets"]) {
    const std::string name = entry["name"];
    SCOPED_TRACE(name);
    const std::filesystem::path path = skelpipe::testing::corpus_main_file(name);
    const json j = file_json(path);
    auto asset = read_gltf(path);
    ASSERT_TRUE(asset) << asset.error().message();
    auto meshes = read_skinned_meshes(*asset);
    ASSERT_TRUE(meshes) << meshes.error().message();
    std::size_t want_meshes = 0;
    for (std::size_t n = 0; n < j.value("nodes", json::array()).size(); ++n) {
      const json& node = j["nodes"][n];
      if (!node.contains("mesh") || !node.contains("skin")) continue;
      SCOPED_TRACE("nodes[" + std::to_string(n) + "]");
      ASSERT_LT(want_meshes, meshes->size());
      const SkinnedMesh& m = (*meshes)[want_meshes++];
      EXPECT_EQ(m.node.value, static_cast<int>(n));
      EXPECT_EQ(m.skin, node["skin"].get<int>());
      EXPECT_EQ(m.mesh, node["mesh"].get<int>());
      const json& primitives = j["meshes"][node["mesh"].get<std::size_t>()]["primitives"];
      ASSERT_EQ(m.primitives.size(), primitives.size());
      const std::size_t skin_joints = j["skins"][node["skin"].get<std::size_t>()]["joints"].size();
      for (std::size_t p = 0; p < primitives.size(); ++p) {
        SCOPED_TRACE("primitive " + std::to_string(p));
        const json& src = primitives[p];
        const MeshPrimitive& got = m.primitives[p];
        const std::size_t vertices = j["accessors"][src["attributes"]["POSITION"].get<std::size_t>()]["count"];
        EXPECT_EQ(got.vertex_count(), vertices);
        EXPECT_EQ(got.normals.size(), src["attributes"].contains("NORMAL") ? vertices : 0u);
        ASSERT_EQ(src.value("mode", 4), 4) << "the corpus has triangle lists only";
        const std::size_t corners =
            src.contains("indices") ? j["accessors"][src["indices"].get<std::size_t>()]["count"].get<std::size_t>()
                                    : vertices;
        // Every triangle of the file is kept unless it repeats a vertex (none in the corpus do).
        EXPECT_EQ(got.triangle_count(), corners / 3);
        int sets = 0;
        while (src["attributes"].contains("JOINTS_" + std::to_string(sets))) ++sets;
        EXPECT_GT(sets, 0);
        EXPECT_EQ(got.influences.sets, sets);
        EXPECT_EQ(got.influences.joints.size(), vertices * 4 * static_cast<std::size_t>(sets));
        EXPECT_EQ(got.influences.weights.size(), got.influences.joints.size());
        for (std::uint16_t joint : got.influences.joints) ASSERT_LT(joint, skin_joints);
        for (std::uint32_t i : got.triangles) ASSERT_LT(i, vertices);
        EXPECT_EQ(got.morph_targets, static_cast<int>(src.value("targets", json::array()).size()));
      }
    }
    EXPECT_EQ(meshes->size(), want_meshes);
    skinned_assets += want_meshes > 0;
  }
  // CesiumMan, RiggedSimple, SimpleSkin, Fox(_gltfpack), PAB_*, CMU_01_01(_gltfpack), Boxing_Toes,
  // SkinnedCylinder(_CubicSpline), AnimationPointer, QuadSkin, UnassignedSkeleton.
  EXPECT_GE(skinned_assets, 17);
}

}  // namespace
}  // namespace skelpipe::io
