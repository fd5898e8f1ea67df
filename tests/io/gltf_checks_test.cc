// The structural checks of `validate` (io/gltf_checks.h). A valid skinned, animated document is
// built in the test and broken one rule at a time: each break gives exactly its code, with the
// catalogue's severity, at the glTF path at fault, and a message that names the key, vertex or
// node. The corpus tests hold the checks to the Khronos glTF-Validator's verdicts, which
// ../shared/corpus/manifest.json records for every asset.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "skelpipe/io/gltf_checks.h"
#include "skelpipe/io/gltf_reader.h"

#include "support/corpus.h"
#include "skelpipe/model/finding.h"

#include "support/gltf_builder.h"
#include "support/temp_dir.h"

namespace skelpipe::io {
namespace {

using nlohmann::json;
using skelpipe::testing::GltfBuilder;
using skelpipe::testing::TempDir;
using skelpipe::testing::write_bytes;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// The valid rig. Every accessor has a bufferView of its own in the one buffer.
//   nodes: 0 "armature" -> 1 "hip" -> 2 "knee", and 0 -> 4 "face" (mesh 1, one morph target);
//          3 "body" (mesh 0, skin 0) is the scene's other root
//   skin 0 "rig": joints [hip, knee], skeleton hip, inverse bind matrices `ibm`
//   mesh 0: 3 vertices, JOINTS_0 UNSIGNED_BYTE and WEIGHTS_0 FLOAT:
//           v0 joint 0 (1); v1 joints 0, 1 (0.5, 0.5); v2 joints 1, 0 (0.25, 0.75)
//   animation 0 "walk", keys at t = 0, 0.5, 1 (`times`, shared by all samplers):
//     channel 0: sampler 0 -> hip translation      channel 1: sampler 1 -> hip rotation
//     channel 2: sampler 2 -> knee scale (STEP)    channel 3: sampler 3 -> face weights
// A test changes `g.doc` or the data (g.set), then calls check().
struct Rig {
  GltfBuilder g;
  int times, translations, rotations, scales, morph_weights, ibm, positions, joints, weights;

  Rig() {
    times = g.add_floats({0, 0.5f, 1}, "SCALAR");
    accessor(times)["min"] = {0.0};
    accessor(times)["max"] = {1.0};
    translations = g.add_floats({0, 1, 0, 0, 1.1f, 0, 0, 1, 0}, "VEC3");
    rotations = g.add_floats({0, 0, 0, 1, 0, 0, 0.38268343f, 0.9238795f, 0, 0, 0, 1}, "VEC4");
    scales = g.add_floats({1, 1, 1, 1, 1, 1, 1, 1, 1}, "VEC3");
    morph_weights = g.add_floats({0, 0.5f, 1}, "SCALAR");
    // joint_T_model at bind: the inverse of the joints' model transforms (hip at y = 1, knee 0.5).
    ibm = g.add_floats({1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1,
                        1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.5f, 0, 1},
                       "MAT4");
    positions = g.add_floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3");
    accessor(positions)["min"] = {0, 0, 0};
    accessor(positions)["max"] = {1, 1, 0};
    joints = g.add_integers({0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0}, 5121, "VEC4");
    weights = g.add_floats({1, 0, 0, 0, 0.5f, 0.5f, 0, 0, 0.25f, 0.75f, 0, 0}, "VEC4");
    const int offsets = g.add_floats({0, 0, 0.1f, 0, 0, 0.1f, 0, 0, 0.1f}, "VEC3");
    accessor(offsets)["min"] = {0, 0, 0.1};
    accessor(offsets)["max"] = {0, 0, 0.1};

    json& d = g.doc;
    d["scene"] = 0;
    d["scenes"] = {{{"nodes", {0, 3}}}};
    d["nodes"] = {
        {{"name", "armature"}, {"children", {1, 4}}},
        {{"name", "hip"}, {"children", {2}}, {"translation", {0, 1, 0}}},
        {{"name", "knee"}, {"translation", {0, -0.5, 0}}},
        {{"name", "body"}, {"mesh", 0}, {"skin", 0}},
        {{"name", "face"}, {"mesh", 1}},
    };
    d["skins"] = {{{"name", "rig"}, {"joints", {1, 2}}, {"skeleton", 1}, {"inverseBindMatrices", ibm}}};
    d["meshes"] = {
        {{"name", "body"},
         {"primitives",
          {{{"attributes", {{"POSITION", positions}, {"JOINTS_0", joints}, {"WEIGHTS_0", weights}}}}}}},
        {{"name", "face"},
         {"weights", {0}},
         {"primitives",
          {{{"attributes", {{"POSITION", positions}}}, {"targets", {{{"POSITION", offsets}}}}}}}}};
    d["animations"] = {
        {{"name", "walk"},
         {"samplers",
          {{{"input", times}, {"output", translations}, {"interpolation", "LINEAR"}},
           {{"input", times}, {"output", rotations}, {"interpolation", "LINEAR"}},
           {{"input", times}, {"output", scales}, {"interpolation", "STEP"}},
           {{"input", times}, {"output", morph_weights}, {"interpolation", "LINEAR"}}}},
         {"channels",
          {{{"sampler", 0}, {"target", {{"node", 1}, {"path", "translation"}}}},
           {{"sampler", 1}, {"target", {{"node", 1}, {"path", "rotation"}}}},
           {{"sampler", 2}, {"target", {{"node", 2}, {"path", "scale"}}}},
           {{"sampler", 3}, {"target", {{"node", 4}, {"path", "weights"}}}}}}}};
  }

  json& accessor(int i) { return g.doc["accessors"][static_cast<std::size_t>(i)]; }
  json& node(int i) { return g.doc["nodes"][static_cast<std::size_t>(i)]; }
  json& skin() { return g.doc["skins"][0]; }
  json& attributes() { return g.doc["meshes"][0]["primitives"][0]["attributes"]; }
  json& sampler(int i) { return g.doc["animations"][0]["samplers"][static_cast<std::size_t>(i)]; }
  json& channel(int i) { return g.doc["animations"][0]["channels"][static_cast<std::size_t>(i)]; }
  json& channels() { return g.doc["animations"][0]["channels"]; }
  // Sets the weights of vertex `v` (all four components).
  void set_weights(std::size_t v, std::vector<double> w) {
    for (std::size_t c = 0; c < 4; ++c) g.set(weights, 4 * v + c, w[c]);
  }
};

std::string dump(const Findings& findings) {
  std::string s;
  for (const Finding& f : findings.all())
    s += "\n  " + f.code + " [" + std::string(to_string(f.severity)) + "] " + f.path + ": " + f.message;
  return s.empty() ? " (no findings)" : s;
}

struct Checked {
  Findings findings;
  std::optional<Asset> asset;
};

Checked check(const GltfBuilder& g, const std::string& name = "rig.gltf") {
  TempDir dir;
  Checked out;
  out.asset = read_and_check(g.write(dir / name), out.findings);
  return out;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// Exactly one finding, an error of `code` at `path` whose message holds every one of `parts`;
// and no Asset, since a structural error stops the read.
void expect_only(const Checked& c, std::string_view code, const std::string& path,
                 const std::vector<std::string>& parts) {
  ASSERT_EQ(c.findings.all().size(), 1u) << "expected one " << code << " at " << path << ", got"
                                         << dump(c.findings);
  const Finding& f = c.findings.all()[0];
  EXPECT_EQ(f.code, code);
  EXPECT_EQ(f.severity, Severity::error);
  ASSERT_NE(find_check(code), nullptr);
  EXPECT_EQ(find_check(code)->severity, Severity::error);
  EXPECT_EQ(f.path, path);
  for (const std::string& part : parts)
    EXPECT_TRUE(contains(f.message, part)) << "\"" << part << "\" not in: " << f.message;
  EXPECT_FALSE(c.asset.has_value()) << "a structural error must stop the read";
}

// Every (code, path) found, in order.
std::vector<std::pair<std::string, std::string>> code_paths(const Checked& c) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const Finding& f : c.findings.all()) out.emplace_back(f.code, f.path);
  return out;
}
using CodePaths = std::vector<std::pair<std::string, std::string>>;

void expect_valid(const Checked& c) {
  EXPECT_TRUE(c.findings.empty()) << dump(c.findings);
  EXPECT_TRUE(c.asset.has_value());
}

// ---------------------------------------------------------------------------------------------
// The baseline, and what happens when the file cannot be read or checked at all

TEST(GltfChecks, TheRigIsValid) {
  Rig rig;
  Checked c = check(rig.g);
  expect_valid(c);
  ASSERT_TRUE(c.asset.has_value());
  ASSERT_EQ(c.asset->scene.animations.size(), 1u);
  EXPECT_EQ(c.asset->scene.animations[0].channels.size(), 4u);
  ASSERT_EQ(c.asset->scene.skins.size(), 1u);
  EXPECT_NE(c.asset->source, nullptr);

  Checked glb = check(rig.g, "rig.glb");
  expect_valid(glb);
}

TEST(GltfChecks, ReportsAFileThatCannotBeReadWithoutAPath) {
  TempDir dir;
  Findings missing;
  EXPECT_FALSE(read_and_check(dir / "nothing_here.glb", missing).has_value());
  ASSERT_EQ(missing.all().size(), 1u) << dump(missing);
  EXPECT_EQ(missing.all()[0].code, "FILE_UNREADABLE");
  EXPECT_EQ(missing.all()[0].severity, Severity::error);
  EXPECT_EQ(missing.all()[0].path, "");
  EXPECT_TRUE(contains(missing.all()[0].message, "no such file")) << missing.all()[0].message;

  write_bytes(dir / "broken.gltf", "{ \"asset\": { \"version\": \"2.0\" ");
  Findings json_error;
  EXPECT_FALSE(read_and_check(dir / "broken.gltf", json_error).has_value());
  ASSERT_EQ(json_error.all().size(), 1u) << dump(json_error);
  EXPECT_EQ(json_error.all()[0].code, "INVALID_JSON");
  EXPECT_EQ(json_error.all()[0].path, "");

  Rig rig;
  const std::string glb = skelpipe::testing::glb_bytes(rig.g.doc, rig.g.bin());
  write_bytes(dir / "truncated.glb", glb.substr(0, glb.size() - 10));
  Findings truncated;
  EXPECT_FALSE(read_and_check(dir / "truncated.glb", truncated).has_value());
  ASSERT_EQ(truncated.all().size(), 1u) << dump(truncated);
  EXPECT_EQ(truncated.all()[0].code, "GLB_UNEXPECTED_END_OF_CHUNK_DATA");  // inside the BIN chunk
}

TEST(GltfChecks, ReportsAnAccessorPastItsBufferViewAsAccessorTooLongAtItsPath) {
  Rig rig;
  rig.accessor(rig.translations)["count"] = 4;  // 48 bytes in a 36-byte bufferView
  Checked c = check(rig.g);
  ASSERT_EQ(c.findings.all().size(), 1u) << dump(c.findings);
  const Finding& f = c.findings.all()[0];
  EXPECT_EQ(f.code, "ACCESSOR_TOO_LONG");
  EXPECT_EQ(f.severity, Severity::error);
  EXPECT_EQ(f.path, "accessors[" + std::to_string(rig.translations) + "]");
  EXPECT_TRUE(contains(f.message, "bufferViews[")) << f.message;
  // The reader's message began with the path; the finding has it as its path, not twice.
  EXPECT_FALSE(contains(f.message, f.path)) << f.message;
  EXPECT_FALSE(c.asset.has_value());
}

// ---------------------------------------------------------------------------------------------
// Buffers, bufferViews and accessors: every problem, under the Khronos code and path

// The codes (and paths) of the error findings, sorted.
using CodeAt = std::pair<std::string, std::string>;  // code, path
std::vector<CodeAt> errors_of(const Checked& c) {
  std::vector<CodeAt> out;
  for (const Finding& f : c.findings.all())
    if (f.severity == Severity::error) out.emplace_back(f.code, f.path);
  std::sort(out.begin(), out.end());
  return out;
}

TEST(GltfChecks, ReportsEveryBufferViewAndAccessorProblemUnderItsKhronosCode) {
  struct Case {
    const char* what;
    std::function<void(Rig&)> brk;
    std::vector<CodeAt> expected;
  };
  const std::vector<Case> cases = {
      {"view past its buffer", [](Rig& r) { r.g.doc["bufferViews"][0]["byteOffset"] = 1000; },
       {{"BUFFER_VIEW_TOO_LONG", "bufferViews[0].byteOffset"}}},
      {"view longer than its buffer", [](Rig& r) { r.g.doc["bufferViews"][0]["byteLength"] = 1000; },
       {{"BUFFER_VIEW_TOO_LONG", "bufferViews[0].byteLength"}}},
      {"zero byteLength", [](Rig& r) { r.g.doc["bufferViews"][0]["byteLength"] = 0; },
       {{"VALUE_NOT_IN_RANGE", "bufferViews[0].byteLength"}}},
      {"no buffer", [](Rig& r) { r.g.doc["bufferViews"][0].erase("buffer"); },
       {{"UNDEFINED_PROPERTY", "bufferViews[0]"}}},
      {"stride past the view",
       [](Rig& r) { r.g.doc["bufferViews"][r.times]["byteStride"] = 16; },  // a 12-byte view
       // ... and the 3 keys at that stride need 36 bytes (as Khronos counts them).
       {{"ACCESSOR_TOO_LONG", "accessors[0]"}, {"BUFFER_VIEW_TOO_BIG_BYTE_STRIDE", "bufferViews[0].byteStride"}}},
      // positions: accessor 6 in bufferView 6, 3 x 12 bytes.
      {"stride not a multiple of 4", [](Rig& r) { r.g.doc["bufferViews"][r.positions]["byteStride"] = 13; },
       {{"ACCESSOR_TOO_LONG", "accessors[6]"}, {"VALUE_MULTIPLE_OF", "bufferViews[6].byteStride"}}},
      {"stride on indices",
       [](Rig& r) {
         r.g.doc["bufferViews"][r.positions]["byteStride"] = 12;
         r.g.doc["bufferViews"][r.positions]["target"] = 34963;
       },
       {{"BUFFER_VIEW_INVALID_BYTE_STRIDE", "bufferViews[6].byteStride"}}},
      {"stride below an element", [](Rig& r) { r.g.doc["bufferViews"][r.positions]["byteStride"] = 8; },
       {{"ACCESSOR_SMALL_BYTESTRIDE", "accessors[6]"}}},
      {"misaligned offset", [](Rig& r) { r.accessor(r.translations)["byteOffset"] = 2; },
       {{"ACCESSOR_OFFSET_ALIGNMENT", "accessors[1].byteOffset"}, {"ACCESSOR_TOO_LONG", "accessors[1]"},
        {"ACCESSOR_TOTAL_OFFSET_ALIGNMENT", "accessors[1]"}}},
      {"byteOffset without bufferView",
       [](Rig& r) {
         r.accessor(r.translations).erase("bufferView");
         r.accessor(r.translations)["byteOffset"] = 0;
       },
       {{"UNSATISFIED_DEPENDENCY", "accessors[1].byteOffset"}}},
      {"normalized FLOAT", [](Rig& r) { r.accessor(r.translations)["normalized"] = true; },
       {{"ACCESSOR_NORMALIZED_INVALID", "accessors[1].normalized"}}},
      {"unresolved bufferView", [](Rig& r) { r.accessor(r.translations)["bufferView"] = 99; },
       {{"UNRESOLVED_REFERENCE", "accessors[1].bufferView"}}},
      {"no count", [](Rig& r) { r.accessor(r.translations).erase("count"); },
       {{"UNDEFINED_PROPERTY", "accessors[1]"}}},
      {"stride as text", [](Rig& r) { r.g.doc["bufferViews"][r.positions]["byteStride"] = "12"; },
       {{"TYPE_MISMATCH", "bufferViews[6].byteStride"}}},
      {"sparse count past the accessor's",
       [](Rig& r) {
         r.accessor(r.translations)["sparse"] = {{"count", 4},
                                                 {"indices", {{"bufferView", r.joints}, {"componentType", 5121}}},
                                                 {"values", {{"bufferView", r.translations}}}};
       },
       {{"ACCESSOR_SPARSE_COUNT_OUT_OF_RANGE", "accessors[1].sparse.count"},
        {"ACCESSOR_TOO_LONG", "accessors[1].sparse.values"}}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    Rig rig;
    c.brk(rig);
    Checked checked = check(rig.g);
    EXPECT_EQ(errors_of(checked), c.expected) << dump(checked.findings);
    EXPECT_FALSE(checked.asset.has_value());
  }
}

TEST(GltfChecks, WarnsOfAnUnusedAccessorOfAnUnknownTypeAndRefusesOneTheSceneReads) {
  Rig rig;
  const int odd = rig.g.add_floats({1, 2, 3}, "VEC3");
  rig.accessor(odd)["type"] = "VEC5";  // unknown_type.gltf: a warning for Khronos
  Checked c = check(rig.g);
  EXPECT_TRUE(errors_of(c).empty()) << dump(c.findings);
  ASSERT_EQ(c.findings.count("VALUE_NOT_IN_LIST"), 1u) << dump(c.findings);
  EXPECT_EQ(c.findings.all()[0].path, "accessors[" + std::to_string(odd) + "].type");
  EXPECT_EQ(c.findings.all()[0].severity, Severity::warning);
  EXPECT_TRUE(c.asset.has_value());

  rig.accessor(rig.translations)["type"] = "VEC5";  // what the hip's translation keys are
  Checked used = check(rig.g);
  EXPECT_EQ(used.findings.count("VALUE_NOT_IN_LIST"), 2u) << dump(used.findings);
  ASSERT_EQ(errors_of(used).size(), 1u) << dump(used.findings);
  EXPECT_EQ(errors_of(used)[0].first, "ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_FORMAT");
  EXPECT_TRUE(contains(used.findings.all()[2].message, "of a type glTF does not define")) << dump(used.findings);
  EXPECT_FALSE(used.asset.has_value());
}

TEST(GltfChecks, ReportsAGlbBufferWithoutItsBinChunk) {
  Rig rig;
  json doc = rig.g.doc;  // buffers[0] without uri, and no BIN chunk behind the JSON
  std::string text = doc.dump();
  while (text.size() % 4) text.push_back(' ');
  std::string glb;
  auto put = [&glb](std::uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
  put(0x46546C67);
  put(2);
  put(static_cast<std::uint32_t>(20 + text.size()));
  put(static_cast<std::uint32_t>(text.size()));
  put(0x4E4F534A);
  glb += text;
  TempDir dir;
  write_bytes(dir / "rig.glb", glb);
  Checked c;
  c.asset = read_and_check(dir / "rig.glb", c.findings);
  EXPECT_EQ(errors_of(c), (std::vector<CodeAt>{{"BUFFER_MISSING_GLB_DATA", "buffers[0]"}})) << dump(c.findings);
}

TEST(GltfChecks, ReportsTheProblemsOfSeveralBufferViewsAndAccessorsTogether) {
  Rig rig;
  rig.g.doc["bufferViews"][0]["byteLength"] = 1000;
  rig.accessor(rig.scales)["normalized"] = true;
  rig.accessor(rig.ibm)["byteOffset"] = 2;
  Checked c = check(rig.g);
  for (const char* code : {"BUFFER_VIEW_TOO_LONG", "ACCESSOR_NORMALIZED_INVALID", "ACCESSOR_MATRIX_ALIGNMENT",
                           "ACCESSOR_OFFSET_ALIGNMENT"})
    EXPECT_GE(c.findings.count(code), 1u) << code << dump(c.findings);
}

TEST(GltfChecks, ChecksEveryFloatAccessorForNaNAndInfinityUsedOrNot) {
  Rig rig;
  const int unused = rig.g.add_floats({1, kInf, 2, kNaN}, "VEC2");
  Checked c = check(rig.g);
  ASSERT_EQ(c.findings.count("ACCESSOR_INVALID_FLOAT"), 2u) << dump(c.findings);
  for (const Finding& f : c.findings.all()) {
    EXPECT_EQ(f.path, "accessors[" + std::to_string(unused) + "]");
  }
  EXPECT_TRUE(contains(c.findings.all()[0].message, "element 0, component 1 is inf")) << dump(c.findings);
  EXPECT_TRUE(contains(c.findings.all()[1].message, "element 1, component 1 is NaN")) << dump(c.findings);
}

TEST(GltfChecks, ComparesDeclaredMinAndMaxWithTheData) {
  Rig rig;
  // Float: compared as float32, so 0.1 declared matches the data's 0.1f.
  const int floats = rig.g.add_floats({0.1f, -2, 0.5f, 3}, "VEC2");
  rig.accessor(floats)["min"] = {0.1, -1};   // component 1 is -2 in the data
  rig.accessor(floats)["max"] = {0.5, 3};
  const int shorts = rig.g.add_integers({-5, 7, 300, 9}, 5122, "VEC2");
  rig.accessor(shorts)["min"] = {-5, 7};
  rig.accessor(shorts)["max"] = {299, 10};  // 300 above, 10 not reached
  Checked c = check(rig.g);
  const std::string f = "accessors[" + std::to_string(floats) + "]";
  const std::string s = "accessors[" + std::to_string(shorts) + "]";
  EXPECT_EQ(errors_of(c), (std::vector<CodeAt>{
                              {"ACCESSOR_ELEMENT_OUT_OF_MAX_BOUND", s + ".max[0]"},
                              {"ACCESSOR_ELEMENT_OUT_OF_MIN_BOUND", f + ".min[1]"},
                              {"ACCESSOR_MAX_MISMATCH", s + ".max[0]"},
                              {"ACCESSOR_MAX_MISMATCH", s + ".max[1]"},
                              {"ACCESSOR_MIN_MISMATCH", f + ".min[1]"}}))
      << dump(c.findings);
}

TEST(GltfChecks, SkipsTheDataChecksOfAccessorsWithoutStoredData) {
  // No bufferView and no sparse: all zeros, unchecked (as Khronos): declared bounds and the
  // zero weights of a skinned mesh are not findings; nor is a buffer without uri.
  Rig rig;
  const int zeros = static_cast<int>(rig.g.doc["accessors"].size());
  rig.g.doc["accessors"].push_back({{"componentType", 5126}, {"count", 3}, {"type", "VEC4"},
                                    {"min", {1, 1, 1, 1}}, {"max", {2, 2, 2, 2}}});
  rig.attributes()["WEIGHTS_0"] = zeros;
  Checked c = check(rig.g);
  EXPECT_TRUE(errors_of(c).empty()) << dump(c.findings);
  EXPECT_TRUE(c.asset.has_value());
}

TEST(GltfChecks, SaysWhyNoSceneIsBuiltFromKeyTimesThatAreZeros) {
  // Key times with no bufferView are zeros: not checked (Khronos), but no Scene can be built
  // from them; an info says so. A reader refusal about something else stays LOAD_FAILED.
  Rig rig;
  rig.accessor(rig.times).erase("bufferView");
  Checked c = check(rig.g);
  EXPECT_TRUE(errors_of(c).empty()) << dump(c.findings);
  ASSERT_EQ(c.findings.count("DATA_NOT_STORED"), 1u) << dump(c.findings);
  EXPECT_EQ(c.findings.all().back().path, "accessors[" + std::to_string(rig.times) + "]");
  EXPECT_FALSE(c.asset.has_value());

  rig.sampler(0)["interpolation"] = "SMOOTH";  // no check names it; the Scene build stops here first
  Checked other = check(rig.g);
  EXPECT_EQ(other.findings.count("LOAD_FAILED"), 1u) << dump(other.findings);
  EXPECT_EQ(other.findings.count("DATA_NOT_STORED"), 0u) << dump(other.findings);
}

TEST(GltfChecks, ChecksABufferWithoutUriForStructureOnly) {
  Rig rig;
  json doc = rig.g.doc;  // buffers[0] without uri: a .gltf that does not hold its data
  TempDir dir;
  write_bytes(dir / "rig.gltf", doc.dump());
  Checked c;
  c.asset = read_and_check(dir / "rig.gltf", c.findings);
  EXPECT_TRUE(errors_of(c).empty()) << dump(c.findings);
  EXPECT_EQ(c.findings.count("DATA_NOT_STORED"), 1u) << dump(c.findings);
  EXPECT_FALSE(c.asset.has_value()) << "no Scene without the key times";

  doc["bufferViews"][0]["byteLength"] = 100000;  // structure is still checked
  write_bytes(dir / "rig.gltf", doc.dump());
  Checked broken;
  broken.asset = read_and_check(dir / "rig.gltf", broken.findings);
  EXPECT_EQ(errors_of(broken), (std::vector<CodeAt>{{"BUFFER_VIEW_TOO_LONG", "bufferViews[0].byteLength"}}))
      << dump(broken.findings);
}

TEST(GltfChecks, ChecksMeshDataByItsUse) {
  Rig rig;
  const int normals = rig.g.add_floats({1, 0, 0, 0, 2, 0, 0, 0, 1}, "VEC3");      // v1 length 2
  const int tangents = rig.g.add_floats({1, 0, 0, 1, 0, 1, 0, 0.5f, 0, 0, 1, -1}, "VEC4");  // v1 w 0.5
  const int colors = rig.g.add_floats({0, 0, 0, 1.5f, 0, 0, 1, 1, 1}, "VEC3");     // v1 red 1.5
  const int indices = rig.g.add_integers({0, 1, 2, 0, 255, 3}, 5121, "SCALAR");   // 3 vertices
  rig.attributes()["NORMAL"] = normals;
  rig.attributes()["TANGENT"] = tangents;
  rig.attributes()["COLOR_0"] = colors;
  rig.g.doc["meshes"][0]["primitives"][0]["indices"] = indices;
  Checked c = check(rig.g);
  const std::string at = "meshes[0].primitives[0].";
  EXPECT_EQ(errors_of(c), (std::vector<CodeAt>{
                              {"ACCESSOR_INDEX_OOB", at + "indices"},
                              {"ACCESSOR_INDEX_OOB", at + "indices"},
                              {"ACCESSOR_INDEX_PRIMITIVE_RESTART", at + "indices"},
                              {"ACCESSOR_INVALID_SIGN", at + "attributes.TANGENT"},
                              {"ACCESSOR_NON_CLAMPED", at + "attributes.COLOR_0"},
                              {"ACCESSOR_VECTOR3_NON_UNIT", at + "attributes.NORMAL"}}))
      << dump(c.findings);
}

TEST(GltfChecks, ReportsAttributesOfUnequalCounts) {
  Rig rig;
  rig.attributes()["NORMAL"] = rig.g.add_floats({1, 0, 0, 0, 1, 0}, "VEC3");  // 2, not 3
  Checked c = check(rig.g);
  EXPECT_EQ(errors_of(c), (std::vector<CodeAt>{
                              {"MESH_PRIMITIVE_UNEQUAL_ACCESSOR_COUNT", "meshes[0].primitives[0].attributes.NORMAL"}}))
      << dump(c.findings);
}

TEST(GltfChecks, ReportsADuplicateJointAndItsNegativeWeight) {
  Rig rig;
  for (std::size_t c = 0; c < 4; ++c) rig.g.set(rig.joints, 4 + c, c < 3 ? 1 : 0);  // v1 joints 1, 1, 1, 0
  rig.set_weights(1, {1, 0.25, -0.5, 0});
  Checked c = check(rig.g);
  EXPECT_EQ(c.findings.count("ACCESSOR_JOINTS_INDEX_DUPLICATE"), 2u) << dump(c.findings);
  EXPECT_EQ(c.findings.count("ACCESSOR_WEIGHTS_NEGATIVE"), 1u) << dump(c.findings);
  EXPECT_EQ(c.findings.count("ACCESSOR_WEIGHTS_NON_NORMALIZED"), 0u) << "1 counted once: sums to 1";
  EXPECT_EQ(c.findings.count("ACCESSOR_JOINTS_USED_ZERO_WEIGHT"), 0u) << "joint 0 with weight 0";

  rig.g.set(rig.joints, 7, 1);  // v1's fourth slot: joint 1, weight 0
  Checked zero = check(rig.g);
  ASSERT_EQ(zero.findings.count("ACCESSOR_JOINTS_USED_ZERO_WEIGHT"), 1u) << dump(zero.findings);
  for (const Finding& f : zero.findings.all())
    if (f.code == "ACCESSOR_JOINTS_USED_ZERO_WEIGHT") {
      EXPECT_EQ(f.severity, Severity::warning);
      EXPECT_EQ(f.path, "meshes[0].primitives[0].attributes.JOINTS_0");
    }
}

TEST(GltfChecks, ReportsWhatOnlyTheReaderRefusesAsLoadFailed) {
  Rig rig;
  // No check names an unknown interpolation (the validator's VALUE_NOT_IN_LIST is a warning); the
  // Scene build refuses it. (A zero node rotation used to be this example: it is ROTATION_NON_UNIT.)
  rig.sampler(0)["interpolation"] = "SMOOTH";
  expect_only(check(rig.g), "LOAD_FAILED", "animations[0].samplers[0].interpolation", {"SMOOTH"});
}

// ---------------------------------------------------------------------------------------------
// References

TEST(GltfChecks, FindsEveryKindOfUnresolvedReference) {
  struct Case {
    std::function<void(Rig&)> brk;
    std::string path;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](Rig& r) { r.node(0)["children"] = {1, 4, 9}; }, "nodes[0].children[2]", "node 9"},
      {[](Rig& r) { r.g.doc["scenes"][0]["nodes"] = {0, 3, 7}; }, "scenes[0].nodes[2]", "node 7"},
      {[](Rig& r) { r.g.doc["scene"] = 2; }, "scene", "scene 2"},
      {[](Rig& r) { r.node(3)["mesh"] = 5; }, "nodes[3].mesh", "mesh 5"},
      {[](Rig& r) { r.node(3)["skin"] = 1; }, "nodes[3].skin", "skin 1"},
      {[](Rig& r) { r.skin()["joints"] = {1, 12}; }, "skins[0].joints[1]", "node 12"},
      {[](Rig& r) { r.skin()["skeleton"] = 8; }, "skins[0].skeleton", "node 8"},
      {[](Rig& r) { r.skin()["inverseBindMatrices"] = 99; }, "skins[0].inverseBindMatrices",
       "accessor 99"},
      {[](Rig& r) { r.channel(2)["target"]["node"] = 6; }, "animations[0].channels[2].target.node",
       "node 6"},
      {[](Rig& r) { r.channel(1)["sampler"] = 4; }, "animations[0].channels[1].sampler",
       "sampler 4"},
      {[](Rig& r) { r.sampler(2)["input"] = 40; }, "animations[0].samplers[2].input", "accessor 40"},
      {[](Rig& r) { r.sampler(0)["output"] = 41; }, "animations[0].samplers[0].output",
       "accessor 41"},
      {[](Rig& r) { r.attributes()["JOINTS_0"] = 42; },
       "meshes[0].primitives[0].attributes.JOINTS_0", "accessor 42"},
      {[](Rig& r) { r.attributes()["WEIGHTS_0"] = 43; },
       "meshes[0].primitives[0].attributes.WEIGHTS_0", "accessor 43"},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.path);
    Rig rig;
    k.brk(rig);
    expect_only(check(rig.g), "UNRESOLVED_REFERENCE", k.path, {k.message});
  }
}

// ---------------------------------------------------------------------------------------------
// Node hierarchy

TEST(GltfChecks, FindsANodeThatIsItsOwnChild) {
  Rig rig;
  rig.g.doc["nodes"].push_back({{"name", "ouroboros"}, {"children", {5}}});
  expect_only(check(rig.g), "NODE_LOOP", "nodes[5]", {"node 5 \"ouroboros\""});
}

TEST(GltfChecks, FindsEveryNodeOfALoop) {
  Rig rig;
  rig.g.doc["nodes"].push_back({{"name", "a"}, {"children", {6}}});
  rig.g.doc["nodes"].push_back({{"name", "b"}, {"children", {7}}});
  rig.g.doc["nodes"].push_back({{"name", "c"}, {"children", {5}}});
  rig.g.doc["nodes"].push_back({{"name", "below"}});  // under the loop, not on it
  rig.g.doc["nodes"][7]["children"] = {5, 8};
  rig.skin()["joints"] = {1, 6};  // a joint in the loop: no root to look for, and no endless walk
  Checked c = check(rig.g);
  ASSERT_EQ(c.findings.all().size(), 3u) << dump(c.findings);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(c.findings.all()[i].code, "NODE_LOOP");
    EXPECT_EQ(c.findings.all()[i].path, "nodes[" + std::to_string(5 + i) + "]");
  }
  EXPECT_TRUE(contains(c.findings.all()[0].message, "\"a\"")) << c.findings.all()[0].message;
  EXPECT_FALSE(c.asset.has_value());
}

TEST(GltfChecks, FindsANodeWithTwoParents) {
  Rig rig;
  rig.g.doc["nodes"].push_back({{"name", "second_parent"}, {"children", {4}}});
  expect_only(check(rig.g), "NODE_PARENT_OVERRIDE", "nodes[5].children[0]",
              {"node 4 \"face\"", "node 0 \"armature\""});
}

TEST(GltfChecks, TheLaterParentOverridesTheEarlierOne) {
  // As in the Khronos validator (checked on its live build): the knee's parent is then the
  // second parent, a root of its own, and the skin's joints have no common root.
  Rig rig;
  rig.g.doc["nodes"].push_back({{"name", "second_parent"}, {"children", {2}}});
  rig.skin().erase("skeleton");
  Checked c = check(rig.g);
  EXPECT_EQ(code_paths(c), (CodePaths{{"NODE_PARENT_OVERRIDE", "nodes[5].children[0]"},
                                      {"SKIN_NO_COMMON_ROOT", "skins[0].joints"}}))
      << dump(c.findings);
}

// ---------------------------------------------------------------------------------------------
// Skinned mesh data

TEST(GltfChecks, FindsJointsWithoutWeights) {
  Rig rig;
  rig.attributes()["JOINTS_1"] = rig.g.add_integers(std::vector<std::int64_t>(12, 0), 5121, "VEC4");
  Checked c = check(rig.g);
  // A primitive whose sets do not pair is not skinned, as the live validator reports it: the
  // skinned body node then has NODE_SKIN_WITH_NON_SKINNED_MESH too.
  EXPECT_EQ(code_paths(c), (CodePaths{{"NODE_SKIN_WITH_NON_SKINNED_MESH", "nodes[3]"},
                                      {"MESH_PRIMITIVE_JOINTS_WEIGHTS_MISMATCH",
                                       "meshes[0].primitives[0].attributes"}}))
      << dump(c.findings);
  EXPECT_TRUE(contains(c.findings.all()[1].message, "2 JOINTS_n")) << c.findings.all()[1].message;
  EXPECT_TRUE(contains(c.findings.all()[1].message, "1 WEIGHTS_n")) << c.findings.all()[1].message;
}

TEST(GltfChecks, FindsAJointIndexPastTheSkin) {
  Rig rig;
  rig.g.set(rig.joints, 4 * 0 + 2, 2);  // vertex 0, component 2 (weight 0): the skin has 2 joints
  expect_only(check(rig.g), "ACCESSOR_JOINTS_INDEX_OOB",
              "meshes[0].primitives[0].attributes.JOINTS_0",
              {"vertex 0", "component 2", "joint 2", "skin 0 \"rig\"", "2 joints"});
}

TEST(GltfChecks, ChecksJointIndicesAgainstTheSmallestSkinUsingTheMesh) {
  Rig rig;
  rig.g.doc["skins"].push_back({{"name", "small"}, {"joints", {1}}});
  rig.g.doc["nodes"].push_back({{"name", "body_too"}, {"mesh", 0}, {"skin", 1}});
  rig.g.doc["scenes"][0]["nodes"].push_back(5);
  rig.set_weights(1, {1, 0, 0, 0});  // vertex 1 keeps joint 1 with weight 0
  Checked c = check(rig.g);
  // Vertex 2 gives joint 1 weight 0.25: outside "small" (1 joint), so it is not summed either.
  ASSERT_EQ(c.findings.count("ACCESSOR_JOINTS_INDEX_OOB"), 2u) << dump(c.findings);
  EXPECT_TRUE(contains(c.findings.all()[0].message, "skin 1 \"small\"")) << dump(c.findings);
  EXPECT_TRUE(contains(c.findings.all()[0].message, "vertex 1")) << dump(c.findings);
  EXPECT_EQ(c.findings.count("ACCESSOR_WEIGHTS_NON_NORMALIZED"), 1u) << dump(c.findings);
}

TEST(GltfChecks, FindsANegativeWeight) {
  Rig rig;
  rig.g.set(rig.joints, 4 * 0 + 1, 1);
  rig.set_weights(0, {1, -0.25, 0, 0});  // not summed, as the validator does: the sum stays 1
  expect_only(check(rig.g), "ACCESSOR_WEIGHTS_NEGATIVE",
              "meshes[0].primitives[0].attributes.WEIGHTS_0",
              {"vertex 0", "component 1", "-0.25"});
}

TEST(GltfChecks, FindsWeightsThatDoNotSumToOne) {
  Rig rig;
  rig.set_weights(1, {0.5, 0.48, 0, 0});
  expect_only(check(rig.g), "ACCESSOR_WEIGHTS_NON_NORMALIZED",
              "meshes[0].primitives[0].attributes.WEIGHTS_0", {"vertex 1", "sum to 0.98"});
}

TEST(GltfChecks, AllowsTheValidatorsFloatTolerancePerWeight) {
  // The validator sums in float32 and allows 2e-7 per non-zero weight: vertex 1 has two.
  Rig rig;
  rig.set_weights(1, {0.5, 0.4999997, 0, 0});  // float sum 0.9999997: off by 3e-7 < 4e-7
  expect_valid(check(rig.g));
  rig.set_weights(1, {0.5, 0.4999995, 0, 0});  // off by 5e-7 > 4e-7
  expect_only(check(rig.g), "ACCESSOR_WEIGHTS_NON_NORMALIZED",
              "meshes[0].primitives[0].attributes.WEIGHTS_0", {"vertex 1", "0.9999995"});
  rig.set_weights(0, {0.9999997, 0, 0, 0});    // one weight: off by 3e-7 > 2e-7
  rig.set_weights(1, {0.5, 0.5, 0, 0});
  expect_only(check(rig.g), "ACCESSOR_WEIGHTS_NON_NORMALIZED",
              "meshes[0].primitives[0].attributes.WEIGHTS_0", {"vertex 0"});
}

TEST(GltfChecks, DecodesNormalizedIntegerWeights) {
  Rig rig;
  // UNSIGNED_BYTE normalized: 255 is 1.0, so 128 + 127 sums to exactly one.
  rig.attributes()["WEIGHTS_0"] = rig.g.add_integers(
      {255, 0, 0, 0, 128, 127, 0, 0, 64, 191, 0, 0}, 5121, "VEC4", /*normalized=*/true);
  expect_valid(check(rig.g));
  rig.attributes()["WEIGHTS_0"] = rig.g.add_integers(
      {255, 0, 0, 0, 128, 127, 0, 0, 64, 190, 0, 0}, 5121, "VEC4", /*normalized=*/true);
  expect_only(check(rig.g), "ACCESSOR_WEIGHTS_NON_NORMALIZED",
              "meshes[0].primitives[0].attributes.WEIGHTS_0", {"vertex 2", "0.996"});
}

TEST(GltfChecks, SumsTheWeightsOfEverySet) {
  Rig rig;
  // Vertex 1 splits its two weights over two sets: 0.5 on joint 0 in set 0, 0.5 on joint 1 in 1.
  rig.set_weights(1, {0.5, 0, 0, 0});
  rig.g.set(rig.joints, 5, 0);  // joint 1 moves to set 1 (a joint with weight 0 is a warning)
  rig.attributes()["JOINTS_1"] =
      rig.g.add_integers({0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0}, 5121, "VEC4");
  const int second = rig.g.add_floats({0, 0, 0, 0, 0.5f, 0, 0, 0, 0, 0, 0, 0}, "VEC4");
  rig.attributes()["WEIGHTS_1"] = second;
  expect_valid(check(rig.g));
  rig.g.set(second, 4, 0.25);
  // One finding per set of the vertex, as the Khronos validator reports it
  // (mesh_data/joints_weights_complex.gltf).
  Checked c = check(rig.g);
  const std::string at = "meshes[0].primitives[0].attributes.";
  EXPECT_EQ(errors_of(c), (std::vector<CodeAt>{{"ACCESSOR_WEIGHTS_NON_NORMALIZED", at + "WEIGHTS_0"},
                                               {"ACCESSOR_WEIGHTS_NON_NORMALIZED", at + "WEIGHTS_1"}}))
      << dump(c.findings);
  for (const Finding& f : c.findings.all())
    for (const char* part : {"vertex 1", "WEIGHTS_0..WEIGHTS_1", "0.75"})
      EXPECT_TRUE(contains(f.message, part)) << f.message;
}

// ---------------------------------------------------------------------------------------------
// Skins

TEST(GltfChecks, FindsJointsWithoutACommonRoot) {
  Rig rig;
  rig.g.doc["nodes"].push_back({{"name", "prop"}});
  rig.g.doc["scenes"][0]["nodes"].push_back(5);
  rig.skin()["joints"] = {1, 5};
  rig.skin().erase("skeleton");
  expect_only(check(rig.g), "SKIN_NO_COMMON_ROOT", "skins[0].joints",
              {"joints[1] (node 5 \"prop\")", "node 0 \"armature\""});
}

TEST(GltfChecks, FindsASkeletonThatIsNotACommonRoot) {
  Rig rig;
  rig.skin()["skeleton"] = 0;  // the armature, above the hip: a common root too
  expect_valid(check(rig.g));
  rig.skin()["skeleton"] = 2;  // the knee is below the hip
  expect_only(check(rig.g), "SKIN_SKELETON_INVALID", "skins[0].skeleton",
              {"node 2 \"knee\"", "joints[0] (node 1 \"hip\")"});
  rig.skin()["skeleton"] = 3;  // another tree
  expect_only(check(rig.g), "SKIN_SKELETON_INVALID", "skins[0].skeleton", {"node 3 \"body\""});
}

TEST(GltfChecks, FindsInverseBindMatricesOfTheWrongFormat) {
  Rig rig;
  rig.accessor(rig.ibm)["type"] = "VEC4";  // the same bytes as 8 VEC4
  rig.accessor(rig.ibm)["count"] = 8;
  expect_only(check(rig.g), "SKIN_IBM_INVALID_FORMAT", "skins[0].inverseBindMatrices",
              {"VEC4 FLOAT", "MAT4 FLOAT"});
}

TEST(GltfChecks, FindsTooFewInverseBindMatrices) {
  Rig rig;
  rig.accessor(rig.ibm)["count"] = 1;
  expect_only(check(rig.g), "INVALID_IBM_ACCESSOR_COUNT", "skins[0].inverseBindMatrices",
              {"1 matrix for 2 joints"});
}

TEST(GltfChecks, FindsAnInverseBindMatrixThatIsNotAffine) {
  Rig rig;
  rig.g.set(rig.ibm, 16 + 11, 0.5);  // matrix 1, column 2, row 3
  expect_only(check(rig.g), "ACCESSOR_INVALID_IBM", "skins[0].inverseBindMatrices",
              {"matrix 1", "node 2 \"knee\"", "(0, 0, 0.5, 1)"});
  Rig nan;
  nan.g.set(nan.ibm, 13, kNaN);  // matrix 0, the translation's y
  expect_only(check(nan.g), "ACCESSOR_INVALID_IBM", "skins[0].inverseBindMatrices",
              {"matrix 0", "node 1 \"hip\"", "element 13", "NaN"});
}

// ---------------------------------------------------------------------------------------------
// Samplers

TEST(GltfChecks, FindsKeyTimesThatAreNotScalarFloat) {
  Rig rig;
  rig.sampler(2)["input"] = rig.g.add_integers({0, 1, 2}, 5123, "SCALAR");
  rig.accessor(rig.sampler(2)["input"].get<int>())["min"] = {0};  // only the format is wrong
  rig.accessor(rig.sampler(2)["input"].get<int>())["max"] = {2};
  expect_only(check(rig.g), "ANIMATION_SAMPLER_INPUT_ACCESSOR_INVALID_FORMAT",
              "animations[0].samplers[2].input", {"SCALAR UNSIGNED_SHORT", "SCALAR FLOAT"});
}

TEST(GltfChecks, FindsOutputsOfTheWrongFormatForThePath) {
  struct Case {
    int sampler;
    std::function<int(Rig&)> output;
    std::string message;
  };
  const std::vector<Case> cases = {
      {0, [](Rig& r) { return r.g.add_integers({0, 1, 0, 0, 1, 0, 0, 1, 0}, 5122, "VEC3", true); },
       "channels[0] animates translation of node 1 \"hip\""},
      {1, [](Rig& r) { return r.g.add_floats({0, 0, 0, 0, 0, 0, 0, 0, 0}, "VEC3"); },
       "VEC4 FLOAT, or VEC4 BYTE"},
      {1, [](Rig& r) { return r.g.add_integers(std::vector<std::int64_t>(12, 0), 5123, "VEC4"); },
       "VEC4 UNSIGNED_SHORT)"},  // not normalized
      {2, [](Rig& r) { return r.g.add_floats({1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1}, "VEC4"); },
       "scale"},
      {3, [](Rig& r) { return r.g.add_floats({0, 0, 0, 0, 0, 0}, "VEC2"); }, "SCALAR FLOAT"},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.message);
    Rig rig;
    rig.sampler(k.sampler)["output"] = k.output(rig);
    // At the channel's `sampler`, as the validator reports it (channel k uses sampler k).
    expect_only(check(rig.g), "ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_FORMAT",
                "animations[0].channels[" + std::to_string(k.sampler) + "].sampler", {k.message});
  }
}

TEST(GltfChecks, AcceptsNormalizedIntegerRotationsAndWeights) {
  Rig rig;
  rig.sampler(1)["output"] =
      rig.g.add_integers({0, 0, 0, 32767, 0, 0, 12540, 30273, 0, 0, 0, 32767}, 5122, "VEC4", true);
  rig.sampler(3)["output"] = rig.g.add_integers({0, 128, 255}, 5121, "SCALAR", true);
  expect_valid(check(rig.g));
}

TEST(GltfChecks, FindsSamplerDataWithAByteStride) {
  Rig rig;
  rig.g.doc["bufferViews"][rig.accessor(rig.scales)["bufferView"].get<std::size_t>()]["byteStride"] = 12;
  expect_only(check(rig.g), "ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE",
              "animations[0].samplers[2].output",
              {"accessors[" + std::to_string(rig.scales) + "]", "byteStride 12"});
}

TEST(GltfChecks, FindsANegativeKeyTime) {
  Rig rig;
  rig.g.set(rig.times, 0, -0.25);
  rig.accessor(rig.times)["min"] = {-0.25};
  expect_only(check(rig.g), "ACCESSOR_ANIMATION_INPUT_NEGATIVE", "animations[0].samplers[0].input",
              {"key 0 (t=-0.25)"});
}

TEST(GltfChecks, FindsKeyTimesThatDoNotIncreaseOnceForAllSamplersSharingThem) {
  Rig rig;
  rig.g.set(rig.times, 2, 0.5);  // keys 0, 0.5, 0.5; four samplers share the accessor
  rig.accessor(rig.times)["max"] = {0.5};
  expect_only(check(rig.g), "ACCESSOR_ANIMATION_INPUT_NON_INCREASING",
              "animations[0].samplers[0].input", {"key 2 (t=0.5) is not after key 1 (t=0.5)"});
}

TEST(GltfChecks, FindsAnOutputCountThatDoesNotMatchTheKeys) {
  {
    Rig rig;
    rig.sampler(0)["output"] = rig.g.add_floats({0, 1, 0, 0, 1, 0}, "VEC3");
    expect_only(check(rig.g), "ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT",
                "animations[0].channels[0].sampler", {"2 elements, expected 3"});
  }
  {
    Rig rig;
    rig.sampler(0)["interpolation"] = "CUBICSPLINE";  // needs 9: in-tangent, value, out-tangent
    expect_only(check(rig.g), "ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT",
                "animations[0].channels[0].sampler", {"3 elements, expected 9", "CUBICSPLINE"});
  }
  {
    Rig rig;  // a second morph target doubles the weights per key
    const json target = rig.g.doc["meshes"][1]["primitives"][0]["targets"][0];
    rig.g.doc["meshes"][1]["primitives"][0]["targets"].push_back(target);
    rig.g.doc["meshes"][1]["weights"] = {0, 0};
    expect_only(check(rig.g), "ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT",
                "animations[0].channels[3].sampler", {"3 elements, expected 6", "2 morph targets"});
  }
}

TEST(GltfChecks, FindsACubicSplineSamplerWithOneKey) {
  Rig rig;
  rig.sampler(0)["interpolation"] = "CUBICSPLINE";
  const int one_key = rig.g.add_floats({0.5f}, "SCALAR");
  rig.accessor(one_key)["min"] = {0.5};
  rig.accessor(one_key)["max"] = {0.5};
  rig.sampler(0)["input"] = one_key;  // 1 key x 3 = the 3 translations: the count fits
  expect_only(check(rig.g), "ANIMATION_SAMPLER_INPUT_ACCESSOR_TOO_FEW_ELEMENTS",
              "animations[0].samplers[0].input", {"1 key", "at least 2"});
}

TEST(GltfChecks, FindsNonFiniteKeyTimesAndValues) {
  {
    Rig rig;
    rig.g.set(rig.times, 1, kNaN);
    expect_only(check(rig.g), "ACCESSOR_INVALID_FLOAT", "animations[0].samplers[0].input",
                {"key 1", "NaN"});
  }
  {
    Rig rig;
    rig.g.set(rig.translations, 3 * 2 + 1, kInf);
    expect_only(check(rig.g), "ACCESSOR_INVALID_FLOAT", "animations[0].samplers[0].output",
                {"key 2 (t=1)", "component 1", "inf"});
  }
  {
    Rig rig;  // a NaN weight: reported as such, and the vertex's sum is not judged
    rig.set_weights(1, {0.5, kNaN, 0, 0});
    expect_only(check(rig.g), "ACCESSOR_INVALID_FLOAT",
                "meshes[0].primitives[0].attributes.WEIGHTS_0", {"vertex 1", "component 1", "NaN"});
  }
}

TEST(GltfChecks, FindsARotationKeyThatIsNotUnitLength) {
  Rig rig;
  rig.g.set(rig.rotations, 4 * 1 + 3, 0.9);  // key 1: (0, 0, 0.383, 0.9), norm 0.978
  expect_only(check(rig.g), "ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION",
              "animations[0].samplers[1].output", {"key 1 (t=0.5)", "norm 0.97"});

  Rig close;  // norm 1.005 is inside the validator's 0.00769
  close.g.set(close.rotations, 4 * 2 + 3, 1.005);
  expect_valid(check(close.g));

  Rig quantized;  // normalized SHORT keys are decoded and held to the same tolerance
  quantized.sampler(1)["output"] =
      quantized.g.add_integers({0, 0, 0, 32767, 0, 0, 0, 30000, 0, 0, 0, 32767}, 5122, "VEC4", true);
  expect_only(check(quantized.g), "ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION",
              "animations[0].samplers[1].output", {"key 1 (t=0.5)", "norm 0.91"});
}

TEST(GltfChecks, ChecksCubicSplineRotationValuesButNotTangents) {
  Rig rig;
  rig.sampler(1)["interpolation"] = "CUBICSPLINE";
  // Per key: in-tangent, value, out-tangent. Tangents are not rotations: (0, 0, 0, 0) is fine.
  std::vector<float> keys;
  for (int k = 0; k < 3; ++k)
    for (float v : {0.f, 0.f, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 3.f}) keys.push_back(v);
  const int output = rig.g.add_floats(keys, "VEC4");
  rig.sampler(1)["output"] = output;
  expect_valid(check(rig.g));
  rig.g.set(output, 12 * 2 + 4 + 3, 2);  // key 2's value
  expect_only(check(rig.g), "ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION",
              "animations[0].samplers[1].output", {"key 2 (t=1)", "norm 2"});
}

TEST(GltfChecks, ChecksASamplerSharedByChannelsOnce) {
  Rig rig;
  rig.channels().push_back({{"sampler", 1}, {"target", {{"node", 2}, {"path", "rotation"}}}});
  rig.channels().push_back({{"sampler", 1}, {"target", {{"node", 0}, {"path", "rotation"}}}});
  expect_valid(check(rig.g));
  rig.g.set(rig.rotations, 4 * 1 + 3, 0.9);
  expect_only(check(rig.g), "ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION",
              "animations[0].samplers[1].output", {"key 1"});
}

// ---------------------------------------------------------------------------------------------
// Channels

TEST(GltfChecks, FindsAChannelOnANodeGivenByMatrix) {
  Rig rig;
  rig.node(2).erase("translation");
  rig.node(2)["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.5, 0, 1};
  expect_only(check(rig.g), "ANIMATION_CHANNEL_TARGET_NODE_MATRIX", "animations[0].channels[2].target",
              {"scale", "node 2 \"knee\"", "matrix"});
}

TEST(GltfChecks, FindsTwoChannelsWithTheSameTarget) {
  Rig rig;
  rig.channels().push_back({{"sampler", 0}, {"target", {{"node", 1}, {"path", "translation"}}}});
  // At the first channel's target, naming the later one, as the validator reports it.
  expect_only(check(rig.g), "ANIMATION_DUPLICATE_TARGETS", "animations[0].channels[0].target",
              {"translation", "node 1 \"hip\"", "channels[4]"});
}

TEST(GltfChecks, FindsAWeightsChannelWithoutMorphTargets) {
  Rig rig;
  rig.channel(3)["target"]["node"] = 2;
  expect_only(check(rig.g), "ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS",
              "animations[0].channels[3].target", {"node 2 \"knee\"", "no mesh"});
  rig.channel(3)["target"]["node"] = 3;
  expect_only(check(rig.g), "ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS",
              "animations[0].channels[3].target", {"node 3 \"body\"", "no morph targets"});
}

TEST(GltfChecks, SkipsChannelsThatTargetNoNode) {
  Rig rig;
  rig.g.doc["extensionsUsed"] = {"KHR_animation_pointer"};
  // A pointer channel with a sampler of the wrong format for any node path: not checked as one.
  rig.channels().push_back(
      {{"sampler", 3},
       {"target",
        {{"path", "pointer"},
         {"extensions", {{"KHR_animation_pointer", {{"pointer", "/materials/0/alphaCutoff"}}}}}}}});
  Checked c = check(rig.g);
  expect_valid(c);
  ASSERT_TRUE(c.asset.has_value());
  EXPECT_EQ(c.asset->scene.animations[0].channels.size(), 4u);
  EXPECT_EQ(passthrough_channel_count(*c.asset, 0), 1);
}

// ---------------------------------------------------------------------------------------------
// The pass as a whole

TEST(GltfChecks, ReportsEveryProblemNotOnlyTheFirst) {
  Rig rig;
  rig.g.doc["nodes"].push_back({{"name", "second_parent"}, {"children", {4}}});
  rig.skin()["skeleton"] = 2;
  rig.set_weights(1, {0.5, 0.25, 0, 0});
  rig.g.set(rig.times, 2, 0.25);
  rig.g.set(rig.rotations, 3, 0.5);
  rig.channels().push_back({{"sampler", 0}, {"target", {{"node", 1}, {"path", "translation"}}}});
  rig.channel(3)["target"]["node"] = 9;
  Checked c = check(rig.g);
  for (const char* code :
       {"NODE_PARENT_OVERRIDE", "SKIN_SKELETON_INVALID", "ACCESSOR_WEIGHTS_NON_NORMALIZED",
        "ACCESSOR_ANIMATION_INPUT_NON_INCREASING",
        "ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION", "ANIMATION_DUPLICATE_TARGETS",
        "UNRESOLVED_REFERENCE", "ACCESSOR_MAX_MISMATCH"})  // key 2 was the times' declared max
    EXPECT_EQ(c.findings.count(code), 1u) << code << dump(c.findings);
  EXPECT_EQ(c.findings.all().size(), 8u) << dump(c.findings);
  EXPECT_EQ(c.findings.count("LOAD_FAILED"), 0u);
  EXPECT_FALSE(c.asset.has_value());
}

// ---------------------------------------------------------------------------------------------
// The schema's rules (phase-1 refusals get the validator's codes too), extensions, and the
// validator's checks of one node by itself. Each test breaks one rule; the Rig, or the nearby
// variant each test names, passes.

TEST(GltfChecks, FindsEmptyArraysTheSchemaAsksItemsOf) {
  struct Case {
    std::function<void(Rig&)> brk;
    std::string path;
  };
  const std::vector<Case> cases = {
      {[](Rig& r) { r.g.doc["cameras"] = json::array(); }, "cameras"},
      {[](Rig& r) { r.g.doc["extensionsUsed"] = json::array(); }, "extensionsUsed"},
      {[](Rig& r) { r.node(2)["children"] = json::array(); }, "nodes[2].children"},
      {[](Rig& r) { r.g.doc["scenes"].push_back({{"nodes", json::array()}}); }, "scenes[1].nodes"},
      {[](Rig& r) { r.g.doc["meshes"][0]["weights"] = json::array(); }, "meshes[0].weights"},
      {[](Rig& r) { r.g.doc["animations"].push_back({{"channels", json::array()}, {"samplers", {r.sampler(0)}}}); },
       "animations[1].channels"},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.path);
    Rig rig;
    k.brk(rig);
    expect_only(check(rig.g), "EMPTY_ENTITY", k.path, {"empty"});
  }
  Rig rig;  // the same arrays with an item
  rig.g.doc["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 1.0}, {"znear", 0.1}}}}};
  rig.g.doc["extensionsUsed"] = {"EXT_unknown_to_skelpipe"};
  rig.node(2)["children"] = json::array();
  rig.node(2).erase("children");
  expect_valid(check(rig.g));
}

TEST(GltfChecks, EmptyJointsAreAnEmptyEntityNotAMissingCommonRoot) {
  Rig rig;
  rig.skin()["joints"] = json::array();
  rig.skin().erase("skeleton");
  // The mesh's JOINTS_0 then index no joint at all: the validator skips them, as skelpipe does.
  expect_only(check(rig.g), "EMPTY_ENTITY", "skins[0].joints", {"`joints` is empty"});
}

TEST(GltfChecks, FindsRepeatedJointsChildrenSceneNodesAndExtensions) {
  Rig rig;
  rig.g.doc["scenes"][0]["nodes"] = {0, 3, 0};
  expect_only(check(rig.g), "DUPLICATE_ELEMENTS", "scenes[0].nodes[2]", {"node 0", "[0]"});

  Rig joints;
  joints.skin()["joints"] = {1, 2, 1};
  Checked c = check(joints.g);
  EXPECT_EQ(code_paths(c), (CodePaths{{"DUPLICATE_ELEMENTS", "skins[0].joints[2]"},
                                      {"INVALID_IBM_ACCESSOR_COUNT", "skins[0].inverseBindMatrices"}}))
      << dump(c.findings);

  Rig names;
  names.g.doc["extensionsUsed"] = {"EXT_a", "EXT_b", "EXT_a"};
  expect_only(check(names.g), "DUPLICATE_ELEMENTS", "extensionsUsed[2]", {"\"EXT_a\""});
  names.g.doc["extensionsUsed"] = {"EXT_a", "EXT_b"};
  expect_valid(check(names.g));
}

TEST(GltfChecks, FindsExtensionObjectsOfUndeclaredExtensions) {
  Rig rig;
  rig.node(0)["extensions"] = {{"EXT_unknown_to_skelpipe", json::object()}};
  expect_only(check(rig.g), "UNDECLARED_EXTENSION", "nodes[0].extensions.EXT_unknown_to_skelpipe",
              {"extensionsUsed"});
  // Inside `extras` is not the glTF's: not checked.
  rig.node(0).erase("extensions");
  rig.node(0)["extras"] = {{"extensions", {{"EXT_unknown_to_skelpipe", json::object()}}}};
  expect_valid(check(rig.g));
  rig.node(0).erase("extras");
  rig.node(0)["extensions"] = {{"EXT_unknown_to_skelpipe", json::object()}};
  rig.g.doc["extensionsUsed"] = {"EXT_unknown_to_skelpipe"};
  expect_valid(check(rig.g));
}

TEST(GltfChecks, FindsRequiredExtensionsThatAreNotUsedAndUsedOnesThatMustBeRequired) {
  Rig rig;
  rig.g.doc["extensionsUsed"] = {"EXT_a"};
  rig.g.doc["extensionsRequired"] = {"EXT_a", "EXT_b"};
  expect_only(check(rig.g), "UNUSED_EXTENSION_REQUIRED", "extensionsRequired[1]", {"'EXT_b'"});

  Rig quantized;
  quantized.g.doc["extensionsUsed"] = {"EXT_a", "KHR_mesh_quantization"};
  expect_only(check(quantized.g), "NON_REQUIRED_EXTENSION", "extensionsUsed[1]",
              {"'KHR_mesh_quantization' cannot be optional"});
  quantized.g.doc["extensionsRequired"] = {"KHR_mesh_quantization"};
  Checked c = check(quantized.g);
  EXPECT_EQ(c.findings.count("NON_REQUIRED_EXTENSION"), 0u) << dump(c.findings);
  EXPECT_EQ(c.findings.count("UNUSED_EXTENSION_REQUIRED"), 0u) << dump(c.findings);
}

TEST(GltfChecks, FindsAnExtensionObjectWhereItsExtensionDefinesNone) {
  Rig rig;
  rig.g.doc["extensionsUsed"] = {"KHR_mesh_quantization", "KHR_animation_pointer"};
  rig.g.doc["extensionsRequired"] = {"KHR_mesh_quantization"};
  rig.accessor(rig.positions)["extensions"] = {{"KHR_mesh_quantization", json::object()}};
  expect_only(check(rig.g), "UNEXPECTED_EXTENSION_OBJECT",
              "accessors[" + std::to_string(rig.positions) + "].extensions.KHR_mesh_quantization",
              {"no extension objects"});
  rig.accessor(rig.positions).erase("extensions");
  // KHR_animation_pointer's object belongs in the channel's target, not the channel.
  rig.channels().push_back({{"sampler", 0},
                            {"target", {{"path", "pointer"}}},
                            {"extensions", {{"KHR_animation_pointer", {{"pointer", "/nodes/1/translation"}}}}}});
  expect_only(check(rig.g), "UNEXPECTED_EXTENSION_OBJECT",
              "animations[0].channels[4].extensions.KHR_animation_pointer",
              {"animations[].channels[].target"});
}

// A KHR_animation_pointer channel on sampler 0 (translations), as channels[4].
json pointer_channel(json pointer_object) {
  return {{"sampler", 0},
          {"target", {{"path", "pointer"}, {"extensions", {{"KHR_animation_pointer", std::move(pointer_object)}}}}}};
}

TEST(GltfChecks, ChecksKhrAnimationPointerTargets) {
  Rig rig;
  rig.g.doc["extensionsUsed"] = {"KHR_animation_pointer"};
  rig.channels().push_back(pointer_channel({{"pointer", "/nodes/1/translation"}}));
  expect_valid(check(rig.g));
  const std::string at = "animations[0].channels[4].target.extensions.KHR_animation_pointer";

  rig.channel(4)["target"]["node"] = 1;
  expect_only(check(rig.g), "KHR_ANIMATION_POINTER_ANIMATION_CHANNEL_TARGET_NODE", at, {"node"});
  rig.channel(4)["target"].erase("node");

  rig.channel(4)["target"]["path"] = "translation";
  expect_only(check(rig.g), "KHR_ANIMATION_POINTER_ANIMATION_CHANNEL_TARGET_PATH", at,
              {"'pointer'", "'translation'"});
  rig.channel(4)["target"]["path"] = "pointer";

  for (const char* bad : {"nodes/1/translation", "/nodes/1/~2", "/a~"}) {
    SCOPED_TRACE(bad);
    rig.channels()[4] = pointer_channel({{"pointer", bad}});
    expect_only(check(rig.g), "PATTERN_MISMATCH", at + ".pointer", {bad});
  }
  rig.channels()[4] = pointer_channel({{"pointer", "/materials/0/name~1x~0y"}});
  expect_valid(check(rig.g));

  rig.channels()[4] = pointer_channel(json::object());
  expect_only(check(rig.g), "UNDEFINED_PROPERTY", at, {"'pointer'"});
}

TEST(GltfChecks, FindsAChannelWithoutTargetOrPath) {
  Rig rig;
  rig.channel(3).erase("target");
  expect_only(check(rig.g), "UNDEFINED_PROPERTY", "animations[0].channels[3]", {"'target'"});
  Rig path;
  path.channel(3)["target"].erase("path");
  expect_only(check(path.g), "UNDEFINED_PROPERTY", "animations[0].channels[3].target", {"'path'"});
}

TEST(GltfChecks, FindsAMeshWithoutPrimitives) {
  Rig rig;
  rig.g.doc["meshes"].push_back({{"name", "nothing"}});
  expect_only(check(rig.g), "UNDEFINED_PROPERTY", "meshes[2]", {"'primitives'"});
}

TEST(GltfChecks, FindsKeyTimesWithoutMinOrMax) {
  Rig rig;
  rig.accessor(rig.times).erase("max");
  Checked c = check(rig.g);
  // Every sampler uses the times: each is reported, as the validator does.
  EXPECT_EQ(code_paths(c),
            (CodePaths{{"ANIMATION_SAMPLER_INPUT_ACCESSOR_WITHOUT_BOUNDS", "animations[0].samplers[0].input"},
                       {"ANIMATION_SAMPLER_INPUT_ACCESSOR_WITHOUT_BOUNDS", "animations[0].samplers[1].input"},
                       {"ANIMATION_SAMPLER_INPUT_ACCESSOR_WITHOUT_BOUNDS", "animations[0].samplers[2].input"},
                       {"ANIMATION_SAMPLER_INPUT_ACCESSOR_WITHOUT_BOUNDS", "animations[0].samplers[3].input"}}))
      << dump(c.findings);
  EXPECT_TRUE(contains(c.findings.all()[0].message, "accessor.min and accessor.max"));
}

TEST(GltfChecks, FindsANodeWithBothMatrixAndTrs) {
  Rig rig;
  rig.node(0)["matrix"] = {2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  expect_valid(check(rig.g));
  rig.node(0)["translation"] = {2, 1, 0};
  expect_only(check(rig.g), "NODE_MATRIX_TRS", "nodes[0].matrix", {"translation/rotation/scale"});
}

TEST(GltfChecks, FindsAMatrixThatIsNotTrs) {
  Rig rig;
  // T * R * S: translation (1, 2, 3), 90 degrees about z, scale (2, 3, 4).
  rig.node(0)["matrix"] = {0, 2, 0, 0, -3, 0, 0, 0, 0, 0, 4, 0, 1, 2, 3, 1};
  expect_valid(check(rig.g));
  for (const json& m : {json{1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1},
                        json{0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1},       // zero scale
                        json{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0.5, 0, 0, 0, 1},     // projective
                        json{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 2}}) {    // w = 2
    SCOPED_TRACE(m.dump());
    rig.node(0)["matrix"] = m;
    expect_only(check(rig.g), "NODE_MATRIX_NON_TRS", "nodes[0].matrix", {"decomposable"});
  }
  // Rotated columns that are not scaled alike fail the rebuild (its largest column sum differs).
  rig.node(0)["matrix"] = {0.8, 0.6, 0, 0, 0.6, 0.8, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  expect_only(check(rig.g), "NODE_MATRIX_NON_TRS", "nodes[0].matrix", {"decomposable"});
  // The validator's test only compares the largest column sums: a shear whose translation column
  // has the largest sum passes it (the live validator passes this one), and so it passes here
  // (the reader keeps such a matrix as a matrix).
  rig.node(0)["matrix"] = {1, 0, 0, 0, 0.5, 1, 0, 0, 0, 0, 1, 0, 0.45, 1.75, 0.1, 1};
  expect_valid(check(rig.g));
}

TEST(GltfChecks, FindsANodeRotationThatIsNotUnitLength) {
  Rig rig;
  rig.node(0)["rotation"] = {0, 0, 0.70710678, 0.70710678};
  expect_valid(check(rig.g));
  rig.node(0)["rotation"] = {0.1, 0, 0, 1};  // norm 1.005, within the validator's 0.00769
  expect_valid(check(rig.g));
  rig.node(0)["rotation"] = {1, 1, 1, 1};
  expect_only(check(rig.g), "ROTATION_NON_UNIT", "nodes[0].rotation", {"(1, 1, 1, 1)", "norm 2"});
  // A zero rotation too: the reader refuses it as well, but validate names the rule.
  rig.node(0)["rotation"] = {0, 0, 0, 0};
  expect_only(check(rig.g), "ROTATION_NON_UNIT", "nodes[0].rotation", {"norm 0"});
  rig.node(0)["rotation"] = {0, 0, 0, 1.5};
  expect_only(check(rig.g), "VALUE_NOT_IN_RANGE", "nodes[0].rotation[3]", {"1.5"});
}

TEST(GltfChecks, FindsSkinOrWeightsOnANodeWithoutMesh) {
  Rig rig;
  rig.node(0)["skin"] = 0;
  rig.node(2)["weights"] = {0.5};
  Checked c = check(rig.g);
  EXPECT_EQ(code_paths(c), (CodePaths{{"UNSATISFIED_DEPENDENCY", "nodes[0].skin"},
                                      {"UNSATISFIED_DEPENDENCY", "nodes[2].weights"}}))
      << dump(c.findings);
  EXPECT_TRUE(contains(c.findings.all()[0].message, "'mesh' must be defined"));

  Rig unresolved;  // an unresolved skin is both, as the validator has it
  unresolved.node(0)["skin"] = 5;
  Checked u = check(unresolved.g);
  EXPECT_EQ(code_paths(u), (CodePaths{{"UNRESOLVED_REFERENCE", "nodes[0].skin"},
                                      {"UNSATISFIED_DEPENDENCY", "nodes[0].skin"}}))
      << dump(u.findings);
}

TEST(GltfChecks, FindsNodeWeightsThatDoNotMatchTheMorphTargets) {
  Rig rig;
  rig.node(4)["weights"] = {0.5};  // mesh 1 has one morph target
  expect_valid(check(rig.g));
  rig.node(4)["weights"] = {0.5, 0.5};
  expect_only(check(rig.g), "NODE_WEIGHTS_INVALID", "nodes[4].weights",
              {"weights array (2)", "morph targets (1)"});
}

TEST(GltfChecks, FindsASkinOnANodeWhoseMeshHasNoJoints) {
  Rig rig;
  rig.node(4)["skin"] = 0;  // mesh 1 (face) has no JOINTS_n
  expect_only(check(rig.g), "NODE_SKIN_WITH_NON_SKINNED_MESH", "nodes[4]",
              {"node 4 \"face\"", "skin 0 \"rig\"", "JOINTS_n"});
}

TEST(GltfChecks, FindsAnUnresolvedCamera) {
  Rig rig;
  rig.node(0)["camera"] = 0;
  expect_only(check(rig.g), "UNRESOLVED_REFERENCE", "nodes[0].camera", {"camera 0"});
  rig.g.doc["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 1.0}, {"znear", 0.1}}}}};
  expect_valid(check(rig.g));
}

TEST(GltfChecks, FindsASceneNodeThatIsNotARoot) {
  Rig rig;
  rig.g.doc["scenes"][0]["nodes"] = {0, 3, 2};
  expect_only(check(rig.g), "SCENE_NON_ROOT_NODE", "scenes[0].nodes[2]",
              {"node 2 \"knee\"", "child of node 1 \"hip\""});
}

TEST(GltfChecks, FindsASkinnedNodeInASceneWithoutItsJoints) {
  Rig rig;
  rig.g.doc["scenes"].push_back({{"nodes", {3}}});  // the body, without the armature
  expect_only(check(rig.g), "NODE_SKIN_NO_SCENE", "nodes[3]",
              {"node 3 \"body\"", "scenes[1]", "node 0 \"armature\""});
  // In no scene at all, the body asks nothing of any scene.
  rig.g.doc["scenes"] = {{{"nodes", {0}}}};
  expect_valid(check(rig.g));
}

TEST(GltfChecks, FindsInverseBindMatricesWithAByteStride) {
  Rig rig;
  const std::size_t view = rig.accessor(rig.ibm)["bufferView"].get<std::size_t>();
  rig.g.doc["bufferViews"][view]["byteStride"] = 64;  // exactly packed, but declared
  expect_only(check(rig.g), "SKIN_IBM_ACCESSOR_WITH_BYTESTRIDE", "skins[0].inverseBindMatrices",
              {"byteStride 64"});
}

TEST(GltfChecks, FindsSkinJointsNoneOfWhichExists) {
  Rig rig;
  rig.skin()["joints"] = {7};
  rig.skin().erase("skeleton");
  rig.g.doc["meshes"][0]["primitives"][0]["attributes"].erase("JOINTS_0");
  rig.g.doc["meshes"][0]["primitives"][0]["attributes"].erase("WEIGHTS_0");
  Checked c = check(rig.g);
  EXPECT_EQ(code_paths(c), (CodePaths{{"NODE_SKIN_WITH_NON_SKINNED_MESH", "nodes[3]"},
                                      {"UNRESOLVED_REFERENCE", "skins[0].joints[0]"},
                                      {"SKIN_NO_COMMON_ROOT", "skins[0].joints"}}))
      << dump(c.findings);
}

// What the reader refuses before any check runs gets the validator's code, at the validator's path,
// and the finding does not say the path twice.
TEST(GltfChecks, ReportsSchemaRefusalsUnderTheValidatorsCodes) {
  struct Case {
    std::string text;
    std::string code, path, message;
  };
  const std::vector<Case> cases = {
      {"[]", "TYPE_MISMATCH", "", "the JSON top level is of type array, expected an object"},
      {R"({"asset": {"version": "2.0"}, "nodes": 5})", "TYPE_MISMATCH", "nodes",
       "Type mismatch. Property value 5 is not a 'array'."},
      {R"({"asset": {"version": "2.0"}, "nodes": ["n"]})", "ARRAY_TYPE_MISMATCH", "nodes",
       "Type mismatch. Array element \"n\" is not a 'object'."},
      {R"({"nodes": []})", "UNDEFINED_PROPERTY", "", "property 'asset' must be defined"},
      {R"({"asset": {}})", "UNDEFINED_PROPERTY", "asset", "property 'version' must be defined"},
      {R"({"asset": {"version": "1.0"}})", "UNKNOWN_ASSET_MAJOR_VERSION", "asset.version", "\"1.0\""},
      {R"({"asset": {"version": "2.0"}, "animations": [{"samplers": []}]})", "UNDEFINED_PROPERTY",
       "animations[0]", "property 'channels' must be defined"},
      {R"({"asset": {"version": "2.0"}, "skins": [{}]})", "UNDEFINED_PROPERTY", "skins[0]",
       "property 'joints' must be defined"},
      {R"({"asset": {"version": "2.0"}, "skins": [{"joints": "x"}]})", "TYPE_MISMATCH",
       "skins[0].joints", "Type mismatch. Property value \"x\" is not a 'array'."},
      {R"({"asset": {"version": "2.0"}, "skins": [{"joints": [0.5]}]})", "ARRAY_TYPE_MISMATCH",
       "skins[0].joints", "Type mismatch. Array element 0.5 is not a 'integer'."},
      {R"({"asset": {"version": "2.0"}, "materials": [{"emissiveFactor": [1, 1]}]})",
       "ARRAY_LENGTH_NOT_IN_LIST", "materials[0].emissiveFactor",
       "Invalid array length 2. Valid lengths are: 3."},
      {R"({"asset": {"version": "2.0"}, "images": [{}]})", "ONE_OF_MISMATCH", "images[0]",
       "needs exactly one of uri and bufferView"},
      {R"({"asset": {"version": "2.0"}, "animations": [{"channels": [{"sampler": -1, "target": {"path": "rotation"}}],
          "samplers": []}]})",
       "INVALID_INDEX", "animations[0].channels[0].sampler", "-1: an index must be a non-negative integer"},
      // Indices of 2^31 and more are not wrapped to an int (2^40 is not node 0, 2^32 - 1 not "absent").
      {R"({"asset": {"version": "2.0"}, "nodes": [{}], "skins": [{"joints": [1099511627776]}]})",
       "UNRESOLVED_REFERENCE", "skins[0].joints[0]", "node 1099511627776 does not exist (1 nodes)"},
      {R"({"asset": {"version": "2.0"}, "nodes": [{"children": [0, 1099511627776]}]})", "UNRESOLVED_REFERENCE",
       "nodes[0].children[1]", "node 1099511627776 does not exist (1 nodes)"},
      {R"({"asset": {"version": "2.0"}, "nodes": [{"skin": 4294967295}]})", "UNRESOLVED_REFERENCE", "nodes[0].skin",
       "skin 4294967295 does not exist (0 skins)"},
      {R"({"asset": {"version": "2.0"}, "nodes": [{}], "skins": [{"joints": [0], "inverseBindMatrices": 18446744073709551615}]})",
       "UNRESOLVED_REFERENCE", "skins[0].inverseBindMatrices", "accessor 18446744073709551615 does not exist (0 accessors)"},
      {R"({"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"attributes": {"JOINTS_0": 4294967299}}]}]})",
       "UNRESOLVED_REFERENCE", "meshes[0].primitives[0].attributes.JOINTS_0", "accessor 4294967299 does not exist"},
      {R"({"asset": {"version": "2.0"}, "nodes": [{"skin": -2}]})", "INVALID_INDEX", "nodes[0].skin",
       "-2: an index must be a non-negative integer"},
      // Members tinygltf would drop silently for being of the wrong type.
      {R"({"asset": {"version": "2.0"}, "meshes": [], "nodes": [{"mesh": "0"}]})", "TYPE_MISMATCH", "nodes[0].mesh",
       "Type mismatch. Property value \"0\" is not a 'integer'."},
      {R"({"asset": {"version": "2.0"}, "nodes": [{"rotation": ["a", 0, 0, 1]}]})", "ARRAY_TYPE_MISMATCH",
       "nodes[0].rotation", "Type mismatch. Array element \"a\" is not a 'number'."},
      {R"({"asset": {"version": "2.0"}, "nodes": [{"matrix": [1, 0, 0]}]})", "ARRAY_LENGTH_NOT_IN_LIST",
       "nodes[0].matrix", "Invalid array length 3. Valid lengths are: 16."},
      {R"({"asset": {"version": "2.0"}, "nodes": [{"children": null}]})", "TYPE_MISMATCH", "nodes[0].children",
       "Type mismatch. Property value null is not a 'array'."},
      {R"({"asset": {"version": "2.0"}, "nodes": [{"extensions": [1]}]})", "TYPE_MISMATCH", "nodes[0].extensions",
       "Type mismatch. Property value [1] is not a 'object'."},
      {R"({"asset": {"version": "2.0"}, "scenes": [{}], "scene": "x"})", "TYPE_MISMATCH", "scene",
       "Type mismatch. Property value \"x\" is not a 'integer'."},
      {R"({"asset": {"version": "2.0"}, "extensionsUsed": {"a": 1}})", "TYPE_MISMATCH", "extensionsUsed",
       "Type mismatch. Property value {\"a\":1} is not a 'array'."},
      {R"({"asset": {"version": "2.0"}, "nodes": [{}], "skins": [{"joints": [0], "inverseBindMatrices": "0"}]})",
       "TYPE_MISMATCH", "skins[0].inverseBindMatrices", "Type mismatch. Property value \"0\" is not a 'integer'."},
      {R"({"asset": {"version": "2.0"}, "accessors": [{"componentType": 5126, "count": 1, "type": "SCALAR", "sparse": []}]})",
       "TYPE_MISMATCH", "accessors[0].sparse", "Type mismatch. Property value [] is not a 'object'."},
      {R"({"asset": {"version": "2.0"}, "accessors": [{"componentType": 5126, "count": 1, "type": "SCALAR", "normalized": "yes"}]})",
       "TYPE_MISMATCH", "accessors[0].normalized", "Type mismatch. Property value \"yes\" is not a 'boolean'."},
      // 2^63 and more is not negative.
      {R"({"asset": {"version": "2.0"}, "accessors": [{"bufferView": 9223372036854775808, "componentType": 5126,
          "count": 1, "type": "SCALAR"}]})",
       "UNRESOLVED_REFERENCE", "accessors[0].bufferView", "bufferView 9223372036854775808 does not exist (0 bufferViews)"},
  };
  TempDir dir;
  for (const Case& k : cases) {
    SCOPED_TRACE(k.text);
    write_bytes(dir / "schema.gltf", k.text);
    Findings f;
    EXPECT_FALSE(read_and_check(dir / "schema.gltf", f).has_value());
    ASSERT_EQ(f.all().size(), 1u) << dump(f);
    EXPECT_EQ(f.all()[0].code, k.code);
    EXPECT_EQ(f.all()[0].path, k.path);
    EXPECT_TRUE(f.all()[0].message.rfind(k.message, 0) == 0) << f.all()[0].message;
  }
}

// A warning on an accessor (its type is none glTF defines, and nothing reads it) does not hide a
// refusal that comes after it: the file fails validate as it fails every other verb.
TEST(GltfChecks, AWarningDoesNotHideTheReadersRefusal) {
  TempDir dir;
  write_bytes(dir / "a.gltf", R"({"asset": {"version": "2.0"},
    "buffers": [{"byteLength": 8, "uri": "data:application/octet-stream;base64,AAAAAAAAAAA="}],
    "bufferViews": [{"buffer": 0, "byteLength": 8}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 2, "type": "MAT5"}],
    "cameras": [{"type": "fisheye"}], "nodes": [{}], "scenes": [{"nodes": [0]}]})");
  Findings f;
  EXPECT_FALSE(read_and_check(dir / "a.gltf", f).has_value());
  EXPECT_EQ(f.count("VALUE_NOT_IN_LIST"), 1u) << dump(f);
  EXPECT_EQ(f.count("GLTF_INVALID"), 1u) << dump(f);  // the camera type, which tinygltf refuses
  EXPECT_TRUE(f.has_errors()) << dump(f);
}

TEST(GltfChecks, ChecksTheSourceOfAnAssetReadEarlier) {
  // The reader accepts weights that do not sum to 1; check_structure() still finds them.
  Rig rig;
  rig.set_weights(2, {0.25, 0.5, 0, 0});
  TempDir dir;
  auto asset = read_gltf(rig.g.write(dir / "rig.gltf"));
  ASSERT_TRUE(asset.has_value()) << asset.error().message();
  Findings findings;
  check_structure(*asset, findings);
  ASSERT_EQ(findings.all().size(), 1u) << dump(findings);
  EXPECT_EQ(findings.all()[0].code, "ACCESSOR_WEIGHTS_NON_NORMALIZED");
  EXPECT_TRUE(contains(findings.all()[0].message, "vertex 2")) << findings.all()[0].message;

  Findings none;
  check_structure(Asset{}, none);  // built in code: no document to check
  EXPECT_TRUE(none.empty());
}

TEST(GltfChecks, ChecksADeepHierarchyAndALargeSkinInLinearTime) {
  // 100,000 nodes in one chain, every one a joint of one skin. Walking up from every joint would
  // be 5e9 steps; the root test visits each node once.
  Rig rig;
  constexpr int kDepth = 100000;
  json nodes = json::array();
  for (int i = 0; i < kDepth; ++i) {
    json n = {{"translation", {0, 0.01, 0}}};
    if (i + 1 < kDepth) n["children"] = {i + 1};
    nodes.push_back(std::move(n));
  }
  json joints = json::array();
  for (int i = kDepth - 1; i >= 0; --i) joints.push_back(i);
  rig.g.doc = {{"asset", {{"version", "2.0"}}},
               {"scenes", {{{"nodes", {0}}}}},
               {"nodes", std::move(nodes)},
               {"skins", {{{"joints", joints}, {"skeleton", 0}}}}};
  expect_valid(check(rig.g));

  rig.g.doc["skins"][0]["skeleton"] = 1;  // one below the root joint; the reader does not mind
  TempDir dir;
  auto asset = read_gltf(rig.g.write(dir / "deep.gltf"));
  ASSERT_TRUE(asset.has_value()) << asset.error().message();
  Findings findings;
  const auto start = std::chrono::steady_clock::now();
  check_structure(*asset, findings);
  const auto elapsed = std::chrono::steady_clock::now() - start;
  ASSERT_EQ(findings.all().size(), 1u) << dump(findings);
  EXPECT_EQ(findings.all()[0].code, "SKIN_SKELETON_INVALID");
  EXPECT_EQ(findings.all()[0].path, "skins[0].skeleton");
  EXPECT_TRUE(contains(findings.all()[0].message,
                       "node 1 is not an ancestor of joints[" + std::to_string(kDepth - 1) +
                           "] (node 0)"))
      << findings.all()[0].message;
  EXPECT_LT(elapsed, std::chrono::seconds(2));  // milliseconds when linear, even under ASan
}

// ---------------------------------------------------------------------------------------------
// The corpus, against the Khronos glTF-Validator's verdicts recorded in manifest.json

using skelpipe::testing::corpus_main_file;
using skelpipe::testing::corpus_manifest;

// Errors found, including those past the per-code cap.
std::size_t error_count(const Findings& findings) {
  std::size_t n = 0;
  for (const CheckInfo& info : checks())
    if (info.severity == Severity::error) n += findings.count(info.code);
  return n;
}

TEST(GltfChecksCorpus, FindsErrorsExactlyWhereTheKhronosValidatorDoes) {
  ASSERT_GT(corpus_manifest()["assets"].size(), 0u);
  for (const json& entry : corpus_manifest()["assets"]) {
    const std::string name = entry["name"];
    SCOPED_TRACE(name);
    Findings findings;
    const auto asset = read_and_check(corpus_main_file(name), findings);
    const int validator_errors = entry["validator"]["numErrors"];
    EXPECT_EQ(error_count(findings) == 0, validator_errors == 0)
        << "skelpipe " << error_count(findings) << " errors, Khronos " << validator_errors
        << dump(findings);
    EXPECT_EQ(asset.has_value(), validator_errors == 0);
    EXPECT_EQ(findings.count("LOAD_FAILED"), 0u) << dump(findings);
  }
}

TEST(GltfChecksCorpus, CesiumManHasTheValidatorsNonNormalizedWeights) {
  Findings findings;
  EXPECT_FALSE(read_and_check(corpus_main_file("CesiumMan"), findings).has_value());
  EXPECT_EQ(findings.count("ACCESSOR_WEIGHTS_NON_NORMALIZED"), 210u);
  EXPECT_EQ(error_count(findings), 210u) << dump(findings);
  EXPECT_EQ(findings.suppressed("ACCESSOR_WEIGHTS_NON_NORMALIZED"), 190u);
  ASSERT_FALSE(findings.all().empty());
  EXPECT_EQ(findings.all()[0].path, "meshes[0].primitives[0].attributes.WEIGHTS_0");
}

TEST(GltfChecksCorpus, UnassignedSkeletonHasBadMatricesAndStridedSamplerData) {
  Findings findings;
  EXPECT_FALSE(read_and_check(corpus_main_file("UnassignedSkeleton"), findings).has_value());
  // Matrix 0's last row is garbage (the validator: one error per component, 4).
  EXPECT_EQ(findings.count("ACCESSOR_INVALID_IBM"), 1u) << dump(findings);
  // Both samplers' input and output lie in a strided bufferView, as the validator says (4).
  EXPECT_EQ(findings.count("ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE"), 4u) << dump(findings);
  // Joints 3 and 1 are roots of two trees. The validator misses it: its running intersection of
  // the joints' ancestors starts again from the next joint once it is empty.
  EXPECT_EQ(findings.count("SKIN_NO_COMMON_ROOT"), 1u) << dump(findings);
  EXPECT_EQ(error_count(findings), 6u) << dump(findings);
}

TEST(GltfChecksCorpus, ChecksAReadAssetLikeAReadAndCheck) {
  for (const char* name : {"CesiumMan", "Fox", "UnassignedSkeleton"}) {
    SCOPED_TRACE(name);
    Findings direct;
    (void)read_and_check(corpus_main_file(name), direct);
    auto asset = read_gltf(corpus_main_file(name));
    ASSERT_TRUE(asset.has_value()) << asset.error().message();
    Findings later;
    check_structure(*asset, later);
    EXPECT_EQ(later.all(), direct.all());
    EXPECT_EQ(error_count(later), error_count(direct));
  }
}

}  // namespace
}  // namespace skelpipe::io
