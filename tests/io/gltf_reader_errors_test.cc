// Broken documents, built in the test: a valid minimal glTF is mutated one way at a time, and the
// error must name the file and the glTF path at fault (gltf_reader.h, STYLE.md section 5).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <stdlib.h>

#include <nlohmann/json.hpp>

#include "skelpipe/io/gltf_reader.h"

#include "support/gltf_builder.h"
#include "support/temp_dir.h"

namespace skelpipe::io {
namespace {

using nlohmann::json;

// A fresh folder under the system temp dir, removed with everything in it at the end.
using skelpipe::testing::TempDir;
// Writing documents as .gltf with a data: URI or as .glb (shared with gltf_checks_test.cc).
using skelpipe::testing::glb_bytes;
using skelpipe::testing::with_data_uri;
using skelpipe::testing::write_bytes;

// The minimal valid document: nodes 0 "root" -> 1 "child", one scene, one animation with one
// LINEAR translation channel on the child, keys at t = 0 and 1. The one buffer (a data: URI):
//   bufferView 0, bytes  0..7:  key times, float [0, 1]                    (accessor 0)
//   bufferView 1, bytes  8..31: translations, float VEC3 (0,0,0), (1,2,3)  (accessor 1)
//   bufferView 2, bytes 32..35: UNSIGNED_BYTE [1, 0, 7, 0] for sparse indices
//   bufferView 3, bytes 36..59: float VEC3 (5,5,5), (6,6,6) for sparse values
// A test changes `doc` or `bin`, then calls read().
class MinimalGltf {
 public:
  MinimalGltf() {
    put_floats(0, {0.0f, 1.0f});
    put_floats(8, {0, 0, 0, 1, 2, 3});
    bin_[32] = 1;
    bin_[34] = 7;
    put_floats(36, {5, 5, 5, 6, 6, 6});
    doc = {
        {"asset", {{"version", "2.0"}}},
        {"scene", 0},
        {"scenes", {{{"nodes", {0}}}}},
        {"nodes",
         {{{"name", "root"}, {"children", {1}}}, {{"name", "child"}, {"translation", {0, 1, 0}}}}},
        {"buffers", {{{"byteLength", 60}}}},
        {"bufferViews",
         {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 8}},
          {{"buffer", 0}, {"byteOffset", 8}, {"byteLength", 24}},
          {{"buffer", 0}, {"byteOffset", 32}, {"byteLength", 4}},
          {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 24}}}},
        {"accessors",
         {{{"bufferView", 0},
           {"componentType", 5126},
           {"count", 2},
           {"type", "SCALAR"},
           {"min", {0.0}},
           {"max", {1.0}}},
          {{"bufferView", 1}, {"componentType", 5126}, {"count", 2}, {"type", "VEC3"}}}},
        {"animations",
         {{{"name", "move"},
           {"samplers", {{{"input", 0}, {"output", 1}, {"interpolation", "LINEAR"}}}},
           {"channels", {{{"sampler", 0}, {"target", {{"node", 1}, {"path", "translation"}}}}}}}}}};
  }

  json doc;

  void put_floats(std::size_t offset, const std::vector<float>& values) {
    std::memcpy(bin_.data() + offset, values.data(), values.size() * 4);
  }
  const std::vector<unsigned char>& bin() const { return bin_; }

  // `doc` with buffers[0].uri set to the data: URI of the bytes (unless the test gave a uri).
  json finished() const { return with_data_uri(doc, bin_); }

  Result<Asset> read(const TempDir& dir, const std::string& name = "broken.gltf") const {
    write_bytes(dir / name, finished().dump());
    return read_gltf(dir / name);
  }

  // The same document as a .glb: JSON chunk (no buffer uri) and a BIN chunk with the bytes.
  std::string glb() const { return glb_bytes(doc, bin_); }

 private:
  std::vector<unsigned char> bin_ = std::vector<unsigned char>(60, 0);
};

// The read fails and its message names the file and every one of `parts`.
void expect_error(const Result<Asset>& result, const std::filesystem::path& file,
                  const std::vector<std::string>& parts) {
  ASSERT_FALSE(result.has_value()) << "read succeeded, expected an error mentioning " << parts[0];
  const std::string& message = result.error().message();
  for (const std::string& part : parts)
    EXPECT_NE(message.find(part), std::string::npos) << "\"" << part << "\" not in: " << message;
  EXPECT_NE(message.find(file.string()), std::string::npos) << "file name not in: " << message;
}

// ---------------------------------------------------------------------------------------------
// The baseline: the document is valid, so each test below breaks exactly one thing.

TEST(GltfReaderErrors, TheMinimalDocumentIsValid) {
  TempDir dir;
  MinimalGltf g;
  auto asset = g.read(dir);
  ASSERT_TRUE(asset.has_value()) << asset.error().message();
  ASSERT_EQ(asset->scene.nodes.size(), 2u);
  EXPECT_EQ(asset->scene.nodes[1].parent, NodeId(0));
  ASSERT_EQ(asset->scene.animations.size(), 1u);
  const Sampler& s = asset->scene.animations[0].samplers.at(0);
  EXPECT_EQ(s.times, (std::vector<double>{0, 1}));
  EXPECT_EQ(s.values, (std::vector<double>{0, 0, 0, 1, 2, 3}));

  write_bytes(dir / "minimal.glb", g.glb());
  auto glb = read_gltf(dir / "minimal.glb");
  ASSERT_TRUE(glb.has_value()) << glb.error().message();
  EXPECT_EQ(glb->scene.animations.at(0).samplers.at(0).values, s.values);
}

TEST(GltfReaderErrors, AppliesValidSparseSubstitutionInTheMinimalDocument) {
  TempDir dir;
  MinimalGltf g;
  g.doc["accessors"][1]["sparse"] = {{"count", 1},
                                     {"indices", {{"bufferView", 2}, {"componentType", 5121}}},
                                     {"values", {{"bufferView", 3}}}};
  auto asset = g.read(dir);
  ASSERT_TRUE(asset.has_value()) << asset.error().message();
  // Index 1 (first index byte) gets the first sparse value (5, 5, 5).
  EXPECT_EQ(asset->scene.animations[0].samplers[0].values, (std::vector<double>{0, 0, 0, 5, 5, 5}));
}

// ---------------------------------------------------------------------------------------------
// Byte ranges

// tinygltf reads an index through static_cast<int>, and drops a member of the wrong type: the
// reader refuses both before tinygltf sees them, naming the value as written.
TEST(GltfReaderErrors, RefusesIndicesAnIntCannotHoldAndMembersOfTheWrongType) {
  const std::vector<std::pair<std::function<void(json&)>, std::vector<std::string>>> cases = {
      {[](json& d) { d["nodes"][0]["children"] = {1099511627776}; },
       {"nodes[0].children[0]", "node 1099511627776 does not exist (2 nodes)"}},
      {[](json& d) { d["animations"][0]["channels"][0]["target"]["node"] = 4294967295; },
       {"animations[0].channels[0].target.node", "node 4294967295 does not exist"}},
      {[](json& d) { d["nodes"][0]["children"] = nullptr; }, {"nodes[0].children", "is not a 'array'"}},
      {[](json& d) { d["nodes"][1]["translation"] = {0, "a", 0}; },
       {"nodes[1].translation", "Array element \"a\" is not a 'number'"}},
      {[](json& d) { d["accessors"][0]["bufferView"] = -1; }, {"accessors[0].bufferView", "non-negative"}},
      {[](json& d) { d["accessors"][0]["bufferView"] = 9223372036854775808ull; },
       {"accessors[0].bufferView", "bufferView 9223372036854775808 does not exist"}},
  };
  TempDir dir;
  for (const auto& [mutate, parts] : cases) {
    MinimalGltf g;
    mutate(g.doc);
    SCOPED_TRACE(g.doc.dump());
    expect_error(g.read(dir), dir / "broken.gltf", parts);
  }
}

TEST(GltfReaderErrors, RejectsAnAccessorPastItsBufferView) {
  TempDir dir;
  MinimalGltf g;
  g.doc["accessors"][1]["count"] = 3;  // 36 bytes in a 24-byte view
  expect_error(g.read(dir), dir / "broken.gltf", {"accessors[1]", "bufferViews[1]"});
}

TEST(GltfReaderErrors, RejectsAnAccessorWhoseByteOffsetPushesItPastItsBufferView) {
  TempDir dir;
  MinimalGltf g;
  g.doc["accessors"][1]["byteOffset"] = 4;  // 4 + 24 > 24
  expect_error(g.read(dir), dir / "broken.gltf", {"accessors[1]", "bufferViews[1]"});
}

TEST(GltfReaderErrors, RejectsABufferViewPastItsBuffer) {
  TempDir dir;
  MinimalGltf g;
  g.doc["bufferViews"][1]["byteLength"] = 100;  // bytes 8..108 of a 60-byte buffer
  expect_error(g.read(dir), dir / "broken.gltf", {"bufferViews[1]", "buffers[0]"});
}

TEST(GltfReaderErrors, RejectsASparseIndexOutOfRange) {
  TempDir dir;
  MinimalGltf g;
  g.doc["accessors"][1]["sparse"] = {
      {"count", 1},
      {"indices", {{"bufferView", 2}, {"byteOffset", 2}, {"componentType", 5121}}},  // index 7
      {"values", {{"bufferView", 3}}}};
  expect_error(g.read(dir), dir / "broken.gltf", {"accessors[1]", "sparse.indices[0]", "7"});
}

TEST(GltfReaderErrors, RejectsSparseIndicesThatDoNotIncrease) {
  TempDir dir;
  MinimalGltf g;
  g.doc["accessors"][1]["sparse"] = {{"count", 2},  // indices 1, 0
                                     {"indices", {{"bufferView", 2}, {"componentType", 5121}}},
                                     {"values", {{"bufferView", 3}}}};
  expect_error(g.read(dir), dir / "broken.gltf", {"accessors[1]", "sparse.indices[1]"});
}

TEST(GltfReaderErrors, RejectsSparseValuesPastTheirBufferView) {
  TempDir dir;
  MinimalGltf g;
  g.doc["accessors"][1]["sparse"] = {{"count", 1},
                                     {"indices", {{"bufferView", 2}, {"componentType", 5121}}},
                                     {"values", {{"bufferView", 3}, {"byteOffset", 16}}}};
  expect_error(g.read(dir), dir / "broken.gltf",
               {"accessors[1]", "sparse.values", "bufferViews[3]"});
}

TEST(GltfReaderErrors, RejectsASparseCountLargerThanTheAccessor) {
  TempDir dir;
  MinimalGltf g;
  g.doc["accessors"][1]["sparse"] = {{"count", 3},
                                     {"indices", {{"bufferView", 2}, {"componentType", 5121}}},
                                     {"values", {{"bufferView", 3}}}};
  expect_error(g.read(dir), dir / "broken.gltf", {"accessors[1]", "sparse", "count"});
}

TEST(GltfReaderErrors, RejectsAHugeCountQuicklyWithoutAllocatingIt) {
  TempDir dir;
  for (bool with_view : {true, false}) {
    SCOPED_TRACE(with_view ? "with bufferView" : "sparse without bufferView");
    MinimalGltf g;
    json& a = g.doc["accessors"][1];
    a["count"] = std::uint64_t{1} << 31;  // 2^31 VEC3 doubles would be 48 GiB
    if (!with_view) {
      a.erase("bufferView");
      a["sparse"] = {{"count", 1},
                     {"indices", {{"bufferView", 2}, {"componentType", 5121}}},
                     {"values", {{"bufferView", 3}}}};
    }
    const auto start = std::chrono::steady_clock::now();
    auto result = g.read(dir);
    const auto elapsed = std::chrono::steady_clock::now() - start;
    expect_error(result, dir / "broken.gltf", {"accessors[1]"});
    EXPECT_LT(elapsed, std::chrono::seconds(1));
  }
}

TEST(GltfReaderErrors, RejectsAHugeSparseCountQuickly) {
  TempDir dir;
  MinimalGltf g;
  g.doc["accessors"][1]["sparse"] = {{"count", std::uint64_t{1} << 31},
                                     {"indices", {{"bufferView", 2}, {"componentType", 5121}}},
                                     {"values", {{"bufferView", 3}}}};
  const auto start = std::chrono::steady_clock::now();
  expect_error(g.read(dir), dir / "broken.gltf", {"accessors[1]", "sparse"});
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
}

// ---------------------------------------------------------------------------------------------
// Node hierarchy

TEST(GltfReaderErrors, RejectsANodeCycle) {
  TempDir dir;
  MinimalGltf g;
  g.doc["nodes"][1]["children"] = {0};  // 0 -> 1 -> 0
  expect_error(g.read(dir), dir / "broken.gltf", {"nodes[", "cycle"});
}

TEST(GltfReaderErrors, RejectsALongerNodeCycleBelowAValidRoot) {
  TempDir dir;
  MinimalGltf g;
  // 0 -> 1 stays valid; 2 -> 3 -> 4 -> 2 is a cycle no root reaches.
  g.doc["nodes"].push_back({{"name", "a"}, {"children", {3}}});
  g.doc["nodes"].push_back({{"name", "b"}, {"children", {4}}});
  g.doc["nodes"].push_back({{"name", "c"}, {"children", {2}}});
  expect_error(g.read(dir), dir / "broken.gltf", {"nodes[2]", "cycle"});
}

TEST(GltfReaderErrors, RejectsANodeWithTwoParents) {
  TempDir dir;
  MinimalGltf g;
  g.doc["nodes"].push_back({{"name", "second_parent"}, {"children", {1}}});
  expect_error(g.read(dir), dir / "broken.gltf", {"nodes[2].children[0]", "parent"});
}

TEST(GltfReaderErrors, RejectsANodeThatIsItsOwnChild) {
  TempDir dir;
  MinimalGltf g;
  g.doc["nodes"][1]["children"] = {1};
  expect_error(g.read(dir), dir / "broken.gltf", {"nodes[1].children[0]"});
}

TEST(GltfReaderErrors, RejectsAChildOutOfRange) {
  TempDir dir;
  MinimalGltf g;
  g.doc["nodes"][0]["children"] = {1, 9};
  expect_error(g.read(dir), dir / "broken.gltf", {"nodes[0].children[1]", "9"});
}

TEST(GltfReaderErrors, RejectsASceneRootOutOfRange) {
  TempDir dir;
  MinimalGltf g;
  g.doc["scenes"][0]["nodes"] = {0, 5};
  expect_error(g.read(dir), dir / "broken.gltf", {"scenes[0]", "5"});
}

TEST(GltfReaderErrors, RejectsAZeroRotation) {
  TempDir dir;
  MinimalGltf g;
  g.doc["nodes"][1]["rotation"] = {0, 0, 0, 0};
  expect_error(g.read(dir), dir / "broken.gltf", {"nodes[1].rotation"});
}

TEST(GltfReaderErrors, ReadsA100000DeepChainFromAFile) {
  TempDir dir;
  MinimalGltf g;
  constexpr int kDepth = 100000;
  json nodes = json::array();
  for (int i = 0; i < kDepth; ++i) {
    json n = {{"translation", {0, 1, 0}}};
    if (i + 1 < kDepth) n["children"] = {i + 1};
    nodes.push_back(std::move(n));
  }
  g.doc["nodes"] = std::move(nodes);
  g.doc["animations"][0]["channels"][0]["target"]["node"] = kDepth - 1;
  auto asset = g.read(dir, "deep.gltf");
  ASSERT_TRUE(asset.has_value()) << asset.error().message();
  ASSERT_EQ(asset->scene.nodes.size(), static_cast<std::size_t>(kDepth));
  EXPECT_EQ(asset->scene.nodes.back().parent, NodeId(kDepth - 2));
}

// ---------------------------------------------------------------------------------------------
// Animations

TEST(GltfReaderErrors, RejectsKeyTimesThatDoNotIncrease) {
  TempDir dir;
  MinimalGltf g;
  g.put_floats(0, {1.0f, 0.0f});
  expect_error(g.read(dir), dir / "broken.gltf",
               {"animations[0].samplers[0].input", "accessors[0]", "key 1"});
}

TEST(GltfReaderErrors, RejectsRepeatedKeyTimes) {
  TempDir dir;
  MinimalGltf g;
  g.put_floats(0, {0.5f, 0.5f});
  expect_error(g.read(dir), dir / "broken.gltf", {"animations[0].samplers[0].input", "key 1"});
}

TEST(GltfReaderErrors, RejectsNaNKeyTimes) {
  TempDir dir;
  MinimalGltf g;
  g.put_floats(0, {0.0f, std::numeric_limits<float>::quiet_NaN()});
  expect_error(g.read(dir), dir / "broken.gltf", {"animations[0].samplers[0].input", "key 1"});
}

TEST(GltfReaderErrors, RejectsNonFiniteOutputValues) {
  TempDir dir;
  MinimalGltf g;
  g.put_floats(8 + 16, {std::numeric_limits<float>::infinity()});  // key 1, y
  expect_error(g.read(dir), dir / "broken.gltf", {"animations[0].samplers[0].output", "key 1"});
}

TEST(GltfReaderErrors, RejectsAnOutputCountThatDoesNotMatchTheKeys) {
  TempDir dir;
  MinimalGltf g;
  g.doc["accessors"][1]["count"] = 1;
  expect_error(g.read(dir), dir / "broken.gltf",
               {"animations[0].samplers[0].output", "accessors[1]", "2 keys"});
}

TEST(GltfReaderErrors, RejectsCubicSplineOutputsWithoutThreeValuesPerKey) {
  TempDir dir;
  MinimalGltf g;
  g.doc["animations"][0]["samplers"][0]["interpolation"] = "CUBICSPLINE";  // needs 6 VEC3
  expect_error(g.read(dir), dir / "broken.gltf",
               {"animations[0].samplers[0].output", "accessors[1]", "CUBICSPLINE"});
}

TEST(GltfReaderErrors, RejectsAnUnknownInterpolation) {
  TempDir dir;
  MinimalGltf g;
  g.doc["animations"][0]["samplers"][0]["interpolation"] = "SMOOTH";
  expect_error(g.read(dir), dir / "broken.gltf",
               {"animations[0].samplers[0].interpolation", "SMOOTH"});
}

TEST(GltfReaderErrors, RejectsAChannelNodeOutOfRange) {
  TempDir dir;
  MinimalGltf g;
  g.doc["animations"][0]["channels"][0]["target"]["node"] = 7;
  expect_error(g.read(dir), dir / "broken.gltf", {"animations[0].channels[0].target.node", "7"});
}

TEST(GltfReaderErrors, RejectsASamplerOutOfRange) {
  TempDir dir;
  MinimalGltf g;
  g.doc["animations"][0]["channels"][0]["sampler"] = 3;
  expect_error(g.read(dir), dir / "broken.gltf", {"animations[0].channels[0].sampler", "3"});
}

TEST(GltfReaderErrors, RejectsAnOutputOfTheWrongType) {
  TempDir dir;
  MinimalGltf g;
  g.doc["animations"][0]["channels"][0]["target"]["path"] = "rotation";  // VEC3 output
  expect_error(g.read(dir), dir / "broken.gltf",
               {"animations[0].samplers[0].output", "accessors[1]", "VEC4"});
}

TEST(GltfReaderErrors, RejectsIntegerRotationsThatAreNotNormalized) {
  TempDir dir;
  MinimalGltf g;
  g.doc["animations"][0]["channels"][0]["target"]["path"] = "rotation";
  json& a = g.doc["accessors"][1];
  a["componentType"] = 5123;  // UNSIGNED_SHORT VEC4: 2 keys in 16 bytes of the 24-byte view
  a["type"] = "VEC4";
  expect_error(g.read(dir), dir / "broken.gltf",
               {"animations[0].samplers[0].output", "accessors[1]"});
}

TEST(GltfReaderErrors, RejectsAWeightsChannelOnANodeWithoutMorphTargets) {
  TempDir dir;
  MinimalGltf g;
  g.doc["animations"][0]["channels"][0]["target"]["path"] = "weights";
  expect_error(g.read(dir), dir / "broken.gltf", {"animations[0].samplers[0]"});
}

TEST(GltfReaderErrors, RejectsAMissingSamplerInput) {
  TempDir dir;
  MinimalGltf g;
  g.doc["animations"][0]["samplers"][0]["input"] = 9;
  expect_error(g.read(dir), dir / "broken.gltf", {"animations[0].samplers[0].input", "9"});
}

// ---------------------------------------------------------------------------------------------
// Buffers

TEST(GltfReaderErrors, RejectsAMissingExternalBuffer) {
  TempDir dir;
  MinimalGltf g;
  g.doc["buffers"][0]["uri"] = "missing.bin";
  expect_error(g.read(dir), dir / "broken.gltf", {"buffers[0]", "missing.bin"});
}

TEST(GltfReaderErrors, ReadsAnExternalBuffer) {
  TempDir dir;
  MinimalGltf g;
  g.doc["buffers"][0]["uri"] = "data%20file.bin";  // a percent-encoded relative URI
  write_bytes(dir / "data file.bin", std::string(g.bin().begin(), g.bin().end()));
  auto asset = g.read(dir);
  ASSERT_TRUE(asset.has_value()) << asset.error().message();
  EXPECT_EQ(asset->scene.animations[0].samplers[0].values, (std::vector<double>{0, 0, 0, 1, 2, 3}));
}

TEST(GltfReaderErrors, RejectsA2GBDeclaredBufferBehindADataUri) {
  TempDir dir;
  MinimalGltf g;
  json d = g.finished();
  d["buffers"][0]["byteLength"] = std::uint64_t{1} << 31;
  write_bytes(dir / "broken.gltf", d.dump());
  const auto start = std::chrono::steady_clock::now();
  expect_error(read_gltf(dir / "broken.gltf"), dir / "broken.gltf", {"buffers[0].byteLength"});
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
}

TEST(GltfReaderErrors, RejectsA2GBDeclaredExternalBuffer) {
  TempDir dir;
  MinimalGltf g;
  g.doc["buffers"][0]["uri"] = "small.bin";
  g.doc["buffers"][0]["byteLength"] = std::uint64_t{1} << 31;
  write_bytes(dir / "small.bin", std::string(g.bin().begin(), g.bin().end()));
  const auto start = std::chrono::steady_clock::now();
  expect_error(g.read(dir), dir / "broken.gltf", {"buffers[0].byteLength"});
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
}

TEST(GltfReaderErrors, RejectsA2GBDeclaredGlbBuffer) {
  TempDir dir;
  MinimalGltf g;
  g.doc["buffers"][0]["byteLength"] = std::uint64_t{1} << 31;
  write_bytes(dir / "broken.glb", g.glb());
  expect_error(read_gltf(dir / "broken.glb"), dir / "broken.glb", {"buffers[0].byteLength"});
}

TEST(GltfReaderErrors, NamesTheBufferWhenADataUriHoldsMoreThanItsByteLength) {
  TempDir dir;
  MinimalGltf g;
  json d = g.finished();
  d["buffers"][0]["byteLength"] = 56;  // the data URI holds 60 bytes
  write_bytes(dir / "broken.gltf", d.dump());
  auto result = read_gltf(dir / "broken.gltf");
  if (result) {
    // Accepting the first 56 bytes would be fine too, as long as nothing reads past them.
    EXPECT_EQ(result->scene.animations[0].samplers[0].values,
              (std::vector<double>{0, 0, 0, 1, 2, 3}));
  } else {
    expect_error(result, dir / "broken.gltf", {"buffers[0]"});
    EXPECT_LT(result.error().message().size(), 400u) << "the message should not quote the data URI";
  }
}

// ---------------------------------------------------------------------------------------------
// Containers

TEST(GltfReaderErrors, RejectsInvalidJson) {
  TempDir dir;
  write_bytes(dir / "broken.gltf", "{ \"asset\": { \"version\": \"2.0\" ");
  expect_error(read_gltf(dir / "broken.gltf"), dir / "broken.gltf", {"JSON"});
}

TEST(GltfReaderErrors, RejectsJsonThatIsNotAnObject) {
  TempDir dir;
  write_bytes(dir / "broken.gltf", "[1, 2, 3]");
  expect_error(read_gltf(dir / "broken.gltf"), dir / "broken.gltf", {"JSON"});
}

TEST(GltfReaderErrors, RejectsATruncatedGlb) {
  TempDir dir;
  MinimalGltf g;
  const std::string glb = g.glb();
  const std::size_t json_end = 20 + (glb.size() - 20 - 8 - g.bin().size());
  for (std::size_t size :
       {std::size_t{4}, std::size_t{12}, std::size_t{19}, std::size_t{20}, std::size_t{40},
        json_end, json_end + 4, json_end + 8 + 30, glb.size() - 1}) {
    SCOPED_TRACE("truncated to " + std::to_string(size) + " of " + std::to_string(glb.size()));
    write_bytes(dir / "truncated.glb", glb.substr(0, size));
    expect_error(read_gltf(dir / "truncated.glb"), dir / "truncated.glb", {"GLB", "truncated"});
  }
}

TEST(GltfReaderErrors, RejectsAGlbWhoseBinChunkRunsPastTheFile) {
  TempDir dir;
  MinimalGltf g;
  std::string glb = g.glb();
  // The BIN chunk header sits 8 bytes before the bytes; claim 4 more than there are.
  const std::size_t bin_header = glb.size() - g.bin().size() - 8;
  const std::uint32_t longer = static_cast<std::uint32_t>(g.bin().size() + 4);
  std::memcpy(glb.data() + bin_header, &longer, 4);
  write_bytes(dir / "broken.glb", glb);
  expect_error(read_gltf(dir / "broken.glb"), dir / "broken.glb", {"GLB", "BIN"});
}

TEST(GltfReaderErrors, RejectsAGlbOfAnotherVersion) {
  TempDir dir;
  MinimalGltf g;
  std::string glb = g.glb();
  glb[4] = 1;
  write_bytes(dir / "broken.glb", glb);
  expect_error(read_gltf(dir / "broken.glb"), dir / "broken.glb", {"GLB", "version"});
}

TEST(GltfReaderErrors, RejectsAnEmptyFile) {
  TempDir dir;
  write_bytes(dir / "empty.gltf", "");
  expect_error(read_gltf(dir / "empty.gltf"), dir / "empty.gltf", {"empty"});
}

TEST(GltfReaderErrors, RejectsADirectory) {
  TempDir dir;
  std::filesystem::create_directory(dir / "folder.gltf");
  expect_error(read_gltf(dir / "folder.gltf"), dir / "folder.gltf", {"directory"});
}

TEST(GltfReaderErrors, RejectsAMissingFile) {
  TempDir dir;
  expect_error(read_gltf(dir / "nothing_here.glb"), dir / "nothing_here.glb", {"no such file"});
}

}  // namespace
}  // namespace skelpipe::io
