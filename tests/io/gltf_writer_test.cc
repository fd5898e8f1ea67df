// The writer: read -> write -> read gives an equal Scene (every fixture, every corpus asset, .glb
// and .gltf); changed animations get new, tightly packed accessors; what skelpipe does not model
// (KHR_animation_pointer channels, meshes) survives; writes are atomic.
#include "skelpipe/io/gltf_writer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <stdlib.h>

#include <nlohmann/json.hpp>

#include "io/accessor.h"
#include "io/source_document.h"
#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/math/transform.h"
#include "support/scene_builder.h"

#include "support/file_bytes.h"
#include "support/temp_dir.h"

namespace skelpipe::io {
namespace {

using nlohmann::json;

const std::filesystem::path kFixtures = SKELPIPE_FIXTURES_DIR;
const std::filesystem::path kCorpus = SKELPIPE_CORPUS_DIR;
const std::vector<std::string> kFixtureNames = {
    "two_bone_arm.gltf", "strided.gltf",     "sparse.gltf", "normalized_rotation.gltf",
    "cubic_spline.gltf", "no_skeleton.gltf", "step.gltf"};

using skelpipe::testing::TempDir;
using skelpipe::testing::file_bytes;

// The JSON of a written .gltf, or of a .glb's JSON chunk.
json output_json(const std::filesystem::path& path) {
  const std::string bytes = file_bytes(path);
  if (path.extension() == ".glb") {
    std::uint32_t json_length = 0;
    if (bytes.size() < 20) return json();
    std::memcpy(&json_length, bytes.data() + 12, 4);
    return json::parse(bytes.substr(20, json_length));
  }
  return json::parse(bytes);
}

Asset read_ok(const std::filesystem::path& path) {
  auto asset = read_gltf(path);
  if (!asset) {
    ADD_FAILURE() << asset.error().message();
    return Asset{};
  }
  return std::move(*asset);
}

WriteReport write_ok(const Asset& asset, const std::filesystem::path& out) {
  auto report = write_gltf(asset, out);
  if (!report) {
    ADD_FAILURE() << report.error().message();
    return WriteReport{};
  }
  return *report;
}

void expect_no_temporaries(const TempDir& dir) {
  for (const std::string& name : dir.entries())
    EXPECT_EQ(name.find(".skelpipe-tmp"), std::string::npos) << "left behind: " << name;
}

// ---------------------------------------------------------------------------------------------
// Scene equality, exact: untouched animations are copied byte for byte, so every float comes back.

void expect_nodes_equal(const Node& a, const Node& b, const std::string& at) {
  EXPECT_EQ(a.name, b.name) << at;
  EXPECT_EQ(a.parent, b.parent) << at;
  EXPECT_EQ(a.children, b.children) << at;
  EXPECT_EQ(a.translation, b.translation) << at;
  EXPECT_EQ(a.rotation, b.rotation) << at;
  EXPECT_EQ(a.scale, b.scale) << at;
  EXPECT_EQ(a.matrix.has_value(), b.matrix.has_value()) << at;
  if (a.matrix && b.matrix) {
    EXPECT_TRUE(*a.matrix == *b.matrix) << at << ".matrix";
  }
  EXPECT_EQ(a.mesh, b.mesh) << at;
  EXPECT_EQ(a.skin, b.skin) << at;
  EXPECT_EQ(a.morph_target_count, b.morph_target_count) << at;
  EXPECT_EQ(a.weights, b.weights) << at;
}

void expect_samplers_equal(const Sampler& a, const Sampler& b, const std::string& at) {
  EXPECT_EQ(a.interpolation, b.interpolation) << at;
  EXPECT_EQ(a.components, b.components) << at;
  EXPECT_EQ(a.times, b.times) << at << ".times";
  ASSERT_EQ(a.values.size(), b.values.size()) << at << ".values";
  for (std::size_t i = 0; i < a.values.size(); ++i)
    if (a.values[i] != b.values[i]) {
      ADD_FAILURE() << at << ".values[" << i << "]: " << a.values[i] << " != " << b.values[i];
      return;
    }
}

void expect_scenes_equal(const Scene& a, const Scene& b) {
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (std::size_t i = 0; i < a.nodes.size(); ++i)
    expect_nodes_equal(a.nodes[i], b.nodes[i], "nodes[" + std::to_string(i) + "]");
  ASSERT_EQ(a.skins.size(), b.skins.size());
  for (std::size_t i = 0; i < a.skins.size(); ++i) {
    const std::string at = "skins[" + std::to_string(i) + "]";
    EXPECT_EQ(a.skins[i].name, b.skins[i].name) << at;
    EXPECT_EQ(a.skins[i].joints, b.skins[i].joints) << at;
    EXPECT_EQ(a.skins[i].skeleton, b.skins[i].skeleton) << at;
    EXPECT_TRUE(a.skins[i].inverse_bind_matrices == b.skins[i].inverse_bind_matrices) << at;
  }
  ASSERT_EQ(a.animations.size(), b.animations.size());
  for (std::size_t i = 0; i < a.animations.size(); ++i) {
    const std::string at = "animations[" + std::to_string(i) + "]";
    const Animation& x = a.animations[i];
    const Animation& y = b.animations[i];
    EXPECT_EQ(x.name, y.name) << at;
    EXPECT_EQ(x.source_index, y.source_index) << at;
    EXPECT_EQ(x.channels, y.channels) << at;
    ASSERT_EQ(x.samplers.size(), y.samplers.size()) << at;
    for (std::size_t k = 0; k < x.samplers.size(); ++k)
      expect_samplers_equal(x.samplers[k], y.samplers[k],
                            at + ".samplers[" + std::to_string(k) + "]");
  }
  EXPECT_EQ(a.scenes, b.scenes);
  EXPECT_EQ(a.default_scene, b.default_scene);
}

// Reads `source`, writes it as .glb and .gltf, and checks both read back equal, the source file is
// untouched, nothing was rewritten and no temporary file is left.
void expect_round_trip(const std::filesystem::path& source) {
  const std::string before = file_bytes(source);
  Asset asset = read_ok(source);
  ASSERT_NE(asset.source, nullptr);
  TempDir dir;
  for (const char* ext : {".glb", ".gltf"}) {
    SCOPED_TRACE(ext);
    const std::filesystem::path out = dir / ("out" + std::string(ext));
    WriteReport report = write_ok(asset, out);
    EXPECT_EQ(report.animations_rewritten, 0);
    EXPECT_EQ(report.accessors_dropped, 0);
    // Every file of the output: the .glb, or the .gltf, its .bin and its image copies.
    std::uintmax_t written = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir.path()))
      if (std::string(ext) == ".glb" ? e.path() == out : e.path().filename().string().starts_with("out.") &&
                                                             e.path().extension() != ".glb")
        written += e.file_size();
    EXPECT_EQ(report.bytes, written);
    Asset back = read_ok(out);
    expect_scenes_equal(asset.scene, back.scene);
    for (std::size_t i = 0; i < asset.scene.animations.size(); ++i)
      EXPECT_EQ(passthrough_channel_count(back, static_cast<int>(i)),
                passthrough_channel_count(asset, static_cast<int>(i)));
    // glTF 2.0: a .glb keeps its data in the BIN chunk, not in data: URIs (DATA_URI_GLB).
    const json doc = output_json(out);
    if (doc.contains("buffers")) {
      EXPECT_EQ(doc["buffers"].size(), 1u) << "all buffers are merged into one";
      if (std::string(ext) == ".glb") {
        EXPECT_FALSE(doc["buffers"][0].contains("uri"));
      } else {
        EXPECT_EQ(doc["buffers"][0]["uri"], "out.bin");
      }
    }
  }
  expect_no_temporaries(dir);
  EXPECT_TRUE(file_bytes(source) == before) << "the source file changed";
}

TEST(GltfWriter, RoundTripsEveryFixture) {
  for (const std::string& name : kFixtureNames) {
    SCOPED_TRACE(name);
    expect_round_trip(kFixtures / name);
  }
}

TEST(GltfWriter, RoundTripsEveryCorpusAsset) {
  std::ifstream in(kCorpus / "manifest.json");
  ASSERT_TRUE(in) << "no corpus manifest in " << kCorpus;
  const json manifest = json::parse(in);
  ASSERT_GT(manifest["assets"].size(), 0u);
  for (const json& entry : manifest["assets"]) {
    const std::string name = entry["name"];
    SCOPED_TRACE(name);
    expect_round_trip(kCorpus / name / entry["main_file"].get<std::string>());
  }
}

TEST(GltfWriter, KeepsMeshDataDecodable) {
  // The mesh accessors of a written file decode to what the source held (strided, sparse and
  // quantized ones included), so bufferViews were copied and renumbered correctly.
  for (const std::string& name : kFixtureNames) {
    SCOPED_TRACE(name);
    Asset asset = read_ok(kFixtures / name);
    TempDir dir;
    write_ok(asset, dir / "out.glb");
    Asset back = read_ok(dir / "out.glb");
    const auto& before = asset.source->model.accessors;
    const auto& after = back.source->model.accessors;
    ASSERT_EQ(before.size(), after.size());
    for (std::size_t i = 0; i < before.size(); ++i) {
      auto a = read_accessor(*asset.source, static_cast<int>(i), "before");
      auto b = read_accessor(*back.source, static_cast<int>(i), "after");
      ASSERT_TRUE(a && b) << "accessor " << i;
      EXPECT_EQ(a->values, b->values) << "accessor " << i << " \"" << before[i].name << "\"";
      EXPECT_EQ(before[i].name, after[i].name);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// A changed animation

struct Rewritten {
  Asset original;
  Asset back;
  json doc;
  WriteReport report;
  std::vector<double> kept_times;  // of sampler 0, as doubles before writing
  std::vector<double> kept_values;
};

// two_bone_arm with every other key of sampler 0 (shoulder rotation) dropped: keys 1, 3, ..., 29.
Rewritten drop_every_other_key(const TempDir& dir, const std::string& out_name) {
  Rewritten r;
  r.original = read_ok(kFixtures / "two_bone_arm.gltf");
  Asset changed = r.original;
  Sampler& s = changed.scene.animations.at(0).samplers.at(0);
  Sampler thinned = s;
  thinned.times.clear();
  thinned.values.clear();
  for (std::size_t k = 1; k < s.key_count(); k += 2) {
    thinned.times.push_back(s.times[k]);
    thinned.values.insert(thinned.values.end(), s.value(k).begin(), s.value(k).end());
  }
  s = thinned;
  r.kept_times = thinned.times;
  r.kept_values = thinned.values;
  r.report = write_ok(changed, dir / out_name);
  r.back = read_ok(dir / out_name);
  r.doc = output_json(dir / out_name);
  return r;
}

TEST(GltfWriter, WritesAChangedAnimationThatReadsBackChanged) {
  TempDir dir;
  for (const char* out : {"thinned.gltf", "thinned.glb"}) {
    SCOPED_TRACE(out);
    Rewritten r = drop_every_other_key(dir, out);
    EXPECT_EQ(r.report.animations_rewritten, 1);
    ASSERT_EQ(r.back.scene.animations.size(), 1u);
    const Animation& a = r.back.scene.animations[0];
    EXPECT_EQ(a.name, "wave");
    EXPECT_EQ(a.channels, r.original.scene.animations[0].channels);
    const Sampler& s = a.samplers.at(0);
    ASSERT_EQ(s.key_count(), 15u);
    EXPECT_EQ(s.times, r.kept_times);  // float data in, float data out: exact
    ASSERT_EQ(s.values.size(), r.kept_values.size());
    for (std::size_t i = 0; i < s.values.size(); ++i)
      EXPECT_NEAR(s.values[i], r.kept_values[i], 1e-7) << i;
    // The other samplers were rewritten too (new accessors) and keep their data to float precision.
    for (std::size_t k = 1; k < 4; ++k) {
      const Sampler& want = r.original.scene.animations[0].samplers[k];
      EXPECT_EQ(a.samplers[k].times, want.times);
      ASSERT_EQ(a.samplers[k].values.size(), want.values.size());
      for (std::size_t i = 0; i < want.values.size(); ++i)
        ASSERT_NEAR(a.samplers[k].values[i], want.values[i], 1e-7)
            << "sampler " << k << " value " << i;
    }
    // Nodes, skins and meshes are as they were.
    EXPECT_EQ(r.back.scene.nodes.size(), r.original.scene.nodes.size());
    EXPECT_EQ(r.back.scene.skins.at(0).joints, r.original.scene.skins.at(0).joints);
    EXPECT_TRUE(r.back.scene.skins[0].inverse_bind_matrices ==
                r.original.scene.skins[0].inverse_bind_matrices);
    expect_no_temporaries(dir);
  }
}

TEST(GltfWriter, GivesRewrittenKeyTimesTheirMinAndMax) {
  TempDir dir;
  Rewritten r = drop_every_other_key(dir, "thinned.gltf");
  const json& anim = r.doc["animations"][0];
  std::set<std::int64_t> inputs;
  for (const json& s : anim["samplers"]) inputs.insert(s["input"].get<std::int64_t>());
  // Sampler 0 has its own times now; samplers 1-3 share the original 31.
  EXPECT_EQ(inputs.size(), 2u);
  const std::int64_t thinned_input = anim["samplers"][0]["input"];
  for (std::int64_t index : inputs) {
    const json& a = r.doc["accessors"][static_cast<std::size_t>(index)];
    const bool thinned = index == thinned_input;
    EXPECT_EQ(a["count"], thinned ? 15 : 31);
    EXPECT_EQ(a["componentType"], 5126);
    EXPECT_EQ(a["type"], "SCALAR");
    ASSERT_TRUE(a.contains("min") && a.contains("max")) << "glTF requires min/max on inputs";
    EXPECT_EQ(a["min"][0].get<double>(), static_cast<float>(thinned ? 1.0 / 30 : 0.0));
    EXPECT_EQ(a["max"][0].get<double>(), static_cast<float>(thinned ? 29.0 / 30 : 1.0));
  }
}

// The accessors of animations[anim] share one bufferView, 4-byte aligned, without byteStride, and
// tile it exactly (no gaps, no overlaps, no bytes nobody refers to).
void expect_tightly_packed(const json& doc, std::size_t anim, std::size_t accessor_count) {
  std::set<std::int64_t> used;
  for (const json& s : doc["animations"][anim]["samplers"]) {
    used.insert(s["input"].get<std::int64_t>());
    used.insert(s["output"].get<std::int64_t>());
  }
  EXPECT_EQ(used.size(), accessor_count);
  std::set<std::int64_t> views;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> ranges;  // byteOffset, byteLength
  for (std::int64_t index : used) {
    const json& a = doc["accessors"][static_cast<std::size_t>(index)];
    views.insert(a["bufferView"].get<std::int64_t>());
    const std::uint64_t offset = a.value("byteOffset", std::uint64_t{0});
    EXPECT_EQ(offset % 4, 0u) << "accessor " << index;
    const std::uint64_t components = a["type"] == "SCALAR" ? 1 : a["type"] == "VEC3" ? 3 : 4;
    ranges.emplace_back(offset, a["count"].get<std::uint64_t>() * components * 4);
  }
  ASSERT_EQ(views.size(), 1u) << "all new accessors share one bufferView";
  const json& view = doc["bufferViews"][static_cast<std::size_t>(*views.begin())];
  EXPECT_FALSE(view.contains("byteStride"));
  EXPECT_EQ(view.value("byteOffset", std::uint64_t{0}) % 4, 0u);
  std::sort(ranges.begin(), ranges.end());
  std::uint64_t end = 0;
  for (const auto& [offset, length] : ranges) {
    EXPECT_EQ(offset, end) << "gap or overlap in the packed view";
    end = offset + length;
  }
  EXPECT_EQ(view["byteLength"].get<std::uint64_t>(), end) << "not tightly packed";
}

TEST(GltfWriter, PacksRewrittenDataIntoOneAlignedTightBufferView) {
  TempDir dir;
  for (const char* out : {"thinned.gltf", "thinned.glb"}) {
    SCOPED_TRACE(out);
    Rewritten r = drop_every_other_key(dir, out);
    expect_tightly_packed(r.doc, 0, 6);  // 2 time accessors + 4 outputs
  }
}

TEST(GltfWriter, DropsAccessorsAndViewsNoLongerReferenced) {
  TempDir dir;
  Rewritten r = drop_every_other_key(dir, "thinned.gltf");
  // 11 accessors: 6 for the skin and the mesh, 5 for "wave" (1 time + 4 outputs). The 5 are
  // replaced by 6 new ones (2 times + 4 outputs).
  EXPECT_EQ(r.report.accessors_dropped, 5);
  ASSERT_EQ(r.doc["accessors"].size(), 12u);
  for (const json& a : r.doc["accessors"])
    EXPECT_FALSE(a.value("name", std::string()).starts_with("wave.")) << a.dump();
  // 11 views: 6 kept, 5 animation views dropped, 1 new one.
  EXPECT_EQ(r.doc["bufferViews"].size(), 7u);
  // Every reference is in range, and the mesh still decodes to the source's data.
  for (const json& mesh : r.doc["meshes"])
    for (const json& p : mesh["primitives"])
      for (const auto& [attribute, index] : p["attributes"].items()) {
        ASSERT_LT(index.get<std::size_t>(), r.doc["accessors"].size()) << attribute;
        auto after = read_accessor(*r.back.source, index.get<int>(), attribute);
        int before_index = -1;
        for (std::size_t i = 0; i < r.original.source->model.accessors.size(); ++i)
          if (r.original.source->model.accessors[i].name ==
              r.doc["accessors"][index.get<std::size_t>()]["name"])
            before_index = static_cast<int>(i);
        ASSERT_GE(before_index, 0) << attribute;
        auto before = read_accessor(*r.original.source, before_index, attribute);
        ASSERT_TRUE(before && after);
        EXPECT_EQ(before->values, after->values) << attribute;
      }
}

TEST(GltfWriter, DropsTheAccessorsOfARemovedAnimation) {
  TempDir dir;
  Asset asset = read_ok(kFixtures / "two_bone_arm.gltf");
  asset.scene.animations.clear();
  WriteReport report = write_ok(asset, dir / "still.glb");
  EXPECT_EQ(report.accessors_dropped, 5);
  const json doc = output_json(dir / "still.glb");
  EXPECT_FALSE(doc.contains("animations"));
  EXPECT_EQ(doc["accessors"].size(), 6u);
  EXPECT_EQ(doc["bufferViews"].size(), 6u);
  Asset back = read_ok(dir / "still.glb");
  EXPECT_TRUE(back.scene.animations.empty());
  EXPECT_EQ(back.scene.skins.at(0).inverse_bind_matrices,
            asset.scene.skins.at(0).inverse_bind_matrices);
}

TEST(GltfWriter, WritesANewAnimationBesideAnUntouchedOne) {
  TempDir dir;
  Asset asset = read_ok(kFixtures / "two_bone_arm.gltf");
  Animation& added = asset.scene.animations.emplace_back();
  added.name = "raise";
  testing::SceneBuilder::channel(
      added, NodeId(2), Path::translation,
      testing::linear({0.0, 0.5, 2.0}, {0.25, 0, 0, 0.5, 0.25, 0, 0.25, 0.5, 0.125}, 3));
  testing::SceneBuilder::channel(added, NodeId(4), Path::scale,
                                 testing::step({0.0, 0.5, 2.0}, {1, 1, 1, 2, 2, 2, 1, 1, 1}, 3));
  WriteReport report = write_ok(asset, dir / "two.gltf");
  EXPECT_EQ(report.animations_rewritten, 1);
  EXPECT_EQ(report.accessors_dropped, 0);
  Asset back = read_ok(dir / "two.gltf");
  ASSERT_EQ(back.scene.animations.size(), 2u);
  // The untouched one is verbatim; the new one has exactly the (float-representable) data.
  expect_samplers_equal(back.scene.animations[0].samplers[0], asset.scene.animations[0].samplers[0],
                        "wave");
  EXPECT_EQ(back.scene.animations[0].name, "wave");
  const Animation& raise = back.scene.animations[1];
  EXPECT_EQ(raise.name, "raise");
  EXPECT_EQ(raise.source_index, 1);
  EXPECT_EQ(raise.channels, added.channels);
  ASSERT_EQ(raise.samplers.size(), 2u);
  expect_samplers_equal(raise.samplers[0], added.samplers[0], "raise translation");
  expect_samplers_equal(raise.samplers[1], added.samplers[1], "raise scale");
  // The two samplers have the same key times: one time accessor serves both.
  const json doc = output_json(dir / "two.gltf");
  EXPECT_EQ(doc["animations"][1]["samplers"][0]["input"],
            doc["animations"][1]["samplers"][1]["input"]);
  EXPECT_EQ(doc["animations"][1]["samplers"][1]["interpolation"], "STEP");
}

TEST(GltfWriter, DropsAnAnimationWithoutChannelsAndItsData) {
  // glTF requires at least one channel, so such a clip is not written; neither is its data.
  TempDir dir;
  Asset asset = read_ok(kFixtures / "two_bone_arm.gltf");
  write_ok(asset, dir / "plain.gltf");
  const json plain = output_json(dir / "plain.gltf");
  Animation& orphan = asset.scene.animations.emplace_back();
  orphan.name = "no_channels";
  orphan.samplers.push_back(testing::linear({0, 1}, {0, 0, 0, 1, 1, 1}, 3));
  write_ok(asset, dir / "orphan.gltf");
  const json doc = output_json(dir / "orphan.gltf");
  ASSERT_EQ(doc["animations"].size(), 1u);
  EXPECT_EQ(doc["animations"][0]["name"], "wave");
  // The file is the one written without the clip.
  EXPECT_EQ(doc["accessors"].size(), plain["accessors"].size())
      << "accessors of the dropped clip were written anyway";
  EXPECT_EQ(doc["bufferViews"].size(), plain["bufferViews"].size())
      << "a bufferView for the dropped clip's data was written";
  EXPECT_EQ(doc["buffers"][0]["byteLength"], plain["buffers"][0]["byteLength"])
      << "the dropped clip's bytes were written";
  std::vector<bool> used(doc["accessors"].size(), false);
  for (const json& mesh : doc["meshes"])
    for (const json& p : mesh["primitives"]) {
      for (const auto& [key, index] : p["attributes"].items())
        used.at(index.get<std::size_t>()) = true;
      used.at(p["indices"].get<std::size_t>()) = true;
    }
  for (const json& skin : doc["skins"])
    used.at(skin["inverseBindMatrices"].get<std::size_t>()) = true;
  for (const json& sampler : doc["animations"][0]["samplers"]) {
    used.at(sampler["input"].get<std::size_t>()) = true;
    used.at(sampler["output"].get<std::size_t>()) = true;
  }
  for (std::size_t i = 0; i < used.size(); ++i)
    EXPECT_TRUE(used[i]) << "accessor " << i << " unused";
}

TEST(GltfWriter, WritesCubicSplineAndWeightsSamplersItRebuilt) {
  TempDir dir;
  Asset asset = read_ok(kFixtures / "cubic_spline.gltf");
  Animation& a = asset.scene.animations.at(0);
  a.name = "spline_renamed";  // any change rebuilds the whole animation
  WriteReport report = write_ok(asset, dir / "spline.glb");
  EXPECT_EQ(report.animations_rewritten, 1);
  Asset back = read_ok(dir / "spline.glb");
  ASSERT_EQ(back.scene.animations.size(), 1u);
  EXPECT_EQ(back.scene.animations[0].name, "spline_renamed");
  EXPECT_EQ(back.scene.animations[0].channels, a.channels);
  ASSERT_EQ(back.scene.animations[0].samplers.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k)  // float data, not normalised (CUBICSPLINE): exact
    expect_samplers_equal(back.scene.animations[0].samplers[k], a.samplers[k],
                          "sampler " + std::to_string(k));
  const json doc = output_json(dir / "spline.glb");
  const json& weights_output =
      doc["accessors"][doc["animations"][0]["samplers"][2]["output"].get<std::size_t>()];
  EXPECT_EQ(weights_output["type"], "SCALAR");
  EXPECT_EQ(weights_output["count"], 24);  // 4 keys x 3 (in, value, out) x 2 targets
}

TEST(GltfWriter, RewritesOneAnimationAndKeepsTheOthersVerbatim) {
  TempDir dir;
  Asset asset = read_ok(kCorpus / "Fox" / "Fox.glb");
  ASSERT_EQ(asset.scene.animations.size(), 3u);
  Asset changed = asset;
  Sampler& walk = changed.scene.animations[1].samplers.at(0);
  walk.times.pop_back();  // drop the last key of Walk's first sampler
  walk.values.resize(walk.times.size() * walk.stride());
  WriteReport report = write_ok(changed, dir / "fox.glb");
  EXPECT_EQ(report.animations_rewritten, 1);
  EXPECT_GT(report.accessors_dropped, 0);
  Asset back = read_ok(dir / "fox.glb");
  ASSERT_EQ(back.scene.animations.size(), 3u);
  for (std::size_t i : {0u, 2u}) {  // Survey and Run: byte for byte
    SCOPED_TRACE(asset.scene.animations[i].name);
    EXPECT_EQ(back.scene.animations[i].channels, asset.scene.animations[i].channels);
    ASSERT_EQ(back.scene.animations[i].samplers.size(), asset.scene.animations[i].samplers.size());
    for (std::size_t k = 0; k < asset.scene.animations[i].samplers.size(); ++k)
      expect_samplers_equal(back.scene.animations[i].samplers[k],
                            asset.scene.animations[i].samplers[k], "sampler " + std::to_string(k));
  }
  EXPECT_EQ(back.scene.animations[1].name, "Walk");
  EXPECT_EQ(back.scene.animations[1].samplers.at(0).times, walk.times);
  // The mesh, skin and embedded image survive the compaction.
  EXPECT_TRUE(back.scene.skins.at(0).inverse_bind_matrices ==
              asset.scene.skins.at(0).inverse_bind_matrices);
  const json doc = output_json(dir / "fox.glb");
  ASSERT_EQ(doc["images"].size(), 1u);
  const std::size_t view = doc["images"][0]["bufferView"].get<std::size_t>();
  ASSERT_LT(view, doc["bufferViews"].size());
  const std::span<const unsigned char> image_bytes = back.source->buffers.at(0);
  const std::size_t offset = doc["bufferViews"][view].value("byteOffset", std::size_t{0});
  ASSERT_GE(image_bytes.size(), offset + 8);
  EXPECT_EQ(std::string(image_bytes.begin() + static_cast<std::ptrdiff_t>(offset) + 1,
                        image_bytes.begin() + static_cast<std::ptrdiff_t>(offset) + 4),
            "PNG")
      << "the image bufferView no longer points at the PNG";
}

TEST(GltfWriter, DropsTheSparseViewsOfARewrittenAnimationAndKeepsTheMorphTargets) {
  TempDir dir;
  Asset asset = read_ok(kFixtures / "sparse.gltf");
  asset.scene.animations.at(0).name = "renamed";
  WriteReport report = write_ok(asset, dir / "sparse.gltf");
  // Dropped: the time accessor and the three sparse outputs, with the views only they used (time,
  // tip base, and the four sparse index/value views). The morph target's sparse views stay.
  EXPECT_EQ(report.accessors_dropped, 4);
  const json doc = output_json(dir / "sparse.gltf");
  EXPECT_EQ(doc["accessors"].size(), 11u - 4u + 4u);  // new: 1 shared time + 3 outputs
  EXPECT_EQ(doc["bufferViews"].size(), 14u - 6u + 1u);
  Asset back = read_ok(dir / "sparse.gltf");
  EXPECT_EQ(back.scene.animations.at(0).name, "renamed");
  for (std::size_t k = 0; k < 3; ++k)
    expect_samplers_equal(back.scene.animations[0].samplers.at(k),
                          asset.scene.animations[0].samplers[k], "sampler " + std::to_string(k));
  // The morph target "bulge" (sparse, no bufferView) decodes as before.
  const int bulge = doc["meshes"][0]["primitives"][0]["targets"][0]["POSITION"].get<int>();
  auto before = read_accessor(*asset.source, 1, "bulge");
  auto after = read_accessor(*back.source, bulge, "bulge");
  ASSERT_TRUE(before && after);
  EXPECT_TRUE(after->sparse);
  EXPECT_EQ(before->values, after->values);
}

TEST(GltfWriter, EmbedsExternalImagesInAGlb) {
  TempDir dir;
  Asset asset = read_ok(kCorpus / "AnimationPointer" / "24_animation_pointer.gltf");
  write_ok(asset, dir / "pointer.glb");
  const json doc = output_json(dir / "pointer.glb");
  Asset back = read_ok(dir / "pointer.glb");
  ASSERT_EQ(doc["images"].size(), 7u);
  for (std::size_t i = 0; i < 7; ++i) {
    const json& image = doc["images"][i];
    SCOPED_TRACE(image.dump());
    EXPECT_FALSE(image.contains("uri"));
    ASSERT_TRUE(image.contains("bufferView"));
    ASSERT_TRUE(image.contains("mimeType"));
    const std::string source_uri = asset.source->json["images"][i]["uri"];
    const std::string original = file_bytes(kCorpus / "AnimationPointer" / source_uri);
    const json& view = doc["bufferViews"][image["bufferView"].get<std::size_t>()];
    const std::size_t offset = view.value("byteOffset", std::size_t{0});
    const std::size_t length = view["byteLength"];
    const std::span<const unsigned char> bin = back.source->buffers.at(0);
    ASSERT_LE(offset + length, bin.size());
    EXPECT_TRUE(std::string(bin.begin() + static_cast<std::ptrdiff_t>(offset),
                            bin.begin() + static_cast<std::ptrdiff_t>(offset + length)) == original)
        << "image " << i << " bytes differ from " << source_uri;
  }
}

TEST(GltfWriter, CopiesExternalImagesBesideAGltf) {
  // The output folder must be movable: images are copied beside the .gltf as STEM.imageN.EXT
  // (io/asset_files.h), not referred to by a relative path into the source tree.
  TempDir dir;
  Asset asset = read_ok(kCorpus / "MorphStressTest" / "MorphStressTest.gltf");
  std::filesystem::create_directories(dir / "deeper" / "still");
  const std::filesystem::path out = dir / "deeper" / "still" / "stress.gltf";
  write_ok(asset, out);
  const json doc = output_json(out);
  ASSERT_EQ(doc["images"].size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const json& image = doc["images"][i];
    const std::string uri = image.value("uri", "");
    EXPECT_EQ(uri, "stress.image" + std::to_string(i) + ".png") << image.dump();
    const std::string source_uri = asset.source->json["images"][i]["uri"];
    EXPECT_TRUE(file_bytes(out.parent_path() / uri) == file_bytes(kCorpus / "MorphStressTest" / source_uri))
        << uri << " is not a copy of " << source_uri;
  }
}

TEST(GltfWriter, RefusesToWriteOntoAFileTheAssetWasReadFrom) {
  TempDir dir;
  std::filesystem::copy(kCorpus / "SimpleMorph", dir / "sm");
  std::filesystem::permissions(dir / "sm", std::filesystem::perms::owner_all,  // the corpus is read-only
                               std::filesystem::perm_options::add);
  Asset asset = read_ok(dir / "sm" / "SimpleMorph.gltf");
  const std::string before = file_bytes(dir / "sm" / "simpleMorphAnimation.bin");
  for (const char* name : {"SimpleMorph.gltf", "simpleMorphAnimation.gltf", "simpleMorphGeometry.gltf"}) {
    SCOPED_TRACE(name);
    auto result = write_gltf(asset, dir / "sm" / name);
    ASSERT_FALSE(result.has_value());
    EXPECT_NE(result.error().message().find("skelpipe never replaces a file it reads"), std::string::npos)
        << result.error().message();
  }
  EXPECT_EQ(file_bytes(dir / "sm" / "simpleMorphAnimation.bin"), before);
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"sm", "sm/LICENSE.md", "sm/SimpleMorph.gltf",
                                                      "sm/simpleMorphAnimation.bin", "sm/simpleMorphGeometry.bin"}));
}

// ---------------------------------------------------------------------------------------------
// KHR_animation_pointer

TEST(GltfWriter, KeepsPointerChannelsOfAnUntouchedAnimation) {
  TempDir dir;
  Asset asset = read_ok(kCorpus / "AnimationPointer" / "24_animation_pointer.gltf");
  write_ok(asset, dir / "pointer.glb");
  const json doc = output_json(dir / "pointer.glb");
  ASSERT_TRUE(doc.contains("animations") && doc["animations"].is_array());
  ASSERT_EQ(doc["animations"].size(), 1u);
  EXPECT_EQ(doc["animations"][0]["channels"].size(), 70u);
  Asset back = read_ok(dir / "pointer.glb");
  EXPECT_EQ(passthrough_channel_count(back, 0), 70);
}

TEST(GltfWriter, KeepsPointerChannelsWhenTheirAnimationGetsAModeledChannel) {
  TempDir dir;
  Asset asset = read_ok(kCorpus / "AnimationPointer" / "24_animation_pointer.gltf");
  ASSERT_EQ(asset.scene.animations.size(), 1u);
  Animation& a = asset.scene.animations[0];
  ASSERT_TRUE(a.channels.empty());
  testing::SceneBuilder::channel(a, NodeId(0), Path::translation,
                                 testing::linear({0.0, 1.0}, {0, 0, 0, 0.5, 0.25, 0}, 3));
  WriteReport report = write_ok(asset, dir / "pointer.gltf");
  EXPECT_EQ(report.animations_rewritten, 1);

  const json doc = output_json(dir / "pointer.gltf");
  const json& anim = doc["animations"][0];
  ASSERT_EQ(anim["channels"].size(), 71u);
  int pointer_channels = 0;
  for (const json& ch : anim["channels"]) {
    const std::size_t sampler = ch["sampler"].get<std::size_t>();
    ASSERT_LT(sampler, anim["samplers"].size()) << ch.dump();
    for (const char* part : {"input", "output"})
      ASSERT_LT(anim["samplers"][sampler][part].get<std::size_t>(), doc["accessors"].size())
          << ch.dump();
    if (ch["target"].contains("extensions") &&
        ch["target"]["extensions"].contains("KHR_animation_pointer"))
      ++pointer_channels;
  }
  EXPECT_EQ(pointer_channels, 70);

  Asset back = read_ok(dir / "pointer.gltf");
  EXPECT_EQ(passthrough_channel_count(back, 0), 70);
  ASSERT_EQ(back.scene.animations.at(0).channels.size(), 1u);
  expect_samplers_equal(back.scene.animations[0].samplers.at(0), a.samplers[0], "modeled channel");
  // Each pointer channel still animates the same property with the same data.
  const json& src = asset.source->json["animations"][0];
  std::vector<const json*> original_pointers, written_pointers;
  for (const json& ch : src["channels"]) original_pointers.push_back(&ch);
  for (const json& ch : anim["channels"])
    if (ch["target"].contains("extensions")) written_pointers.push_back(&ch);
  ASSERT_EQ(original_pointers.size(), written_pointers.size());
  for (std::size_t i = 0; i < original_pointers.size(); ++i) {
    const json& before = *original_pointers[i];
    const json& after = *written_pointers[i];
    EXPECT_EQ(before["target"], after["target"]) << i;
    const json& sb = src["samplers"][before["sampler"].get<std::size_t>()];
    const json& sa = anim["samplers"][after["sampler"].get<std::size_t>()];
    EXPECT_EQ(sb.value("interpolation", "LINEAR"), sa.value("interpolation", "LINEAR")) << i;
    for (const char* part : {"input", "output"}) {
      auto x = read_accessor(*asset.source, sb[part].get<int>(), part);
      auto y = read_accessor(*back.source, sa[part].get<int>(), part);
      ASSERT_TRUE(x && y) << i << " " << part;
      EXPECT_EQ(x->values, y->values) << "pointer channel " << i << " " << part;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Scenes built in code

Asset code_asset(Scene scene) {
  Asset asset;
  asset.scene = std::move(scene);
  asset.source = nullptr;
  return asset;
}

TEST(GltfWriter, WritesASceneBuiltInCode) {
  testing::ThreeJoints t = testing::three_joints();
  Asset asset = code_asset(t.scene);
  TempDir dir;
  for (const char* name : {"built.glb", "built.gltf"}) {
    SCOPED_TRACE(name);
    WriteReport report = write_ok(asset, dir / name);
    EXPECT_EQ(report.animations_rewritten, 1);
    Asset back = read_ok(dir / name);
    ASSERT_EQ(back.scene.nodes.size(), 4u);
    for (std::size_t i = 0; i < 4; ++i) {
      const Node& a = t.scene.nodes[i];
      const Node& b = back.scene.nodes[i];
      EXPECT_EQ(b.name, a.name);
      EXPECT_EQ(b.parent, a.parent);
      EXPECT_EQ(b.children, a.children);
      EXPECT_EQ(b.translation, a.translation);
      EXPECT_EQ(b.scale, a.scale);
      EXPECT_TRUE(same_rotation(b.rotation, a.rotation, 1e-15)) << i;
    }
    EXPECT_EQ(back.scene.scenes, t.scene.scenes);
    EXPECT_EQ(back.scene.default_scene, 0);
    ASSERT_EQ(back.scene.animations.size(), 1u);
    const Animation& a = back.scene.animations[0];
    EXPECT_EQ(a.name, "four_keys");
    EXPECT_EQ(a.channels, t.scene.animations[0].channels);
    ASSERT_EQ(a.samplers.size(), 3u);
    expect_samplers_equal(a.samplers[0], t.scene.animations[0].samplers[0], "translation");
    expect_samplers_equal(a.samplers[2], t.scene.animations[0].samplers[2], "scale (STEP)");
    EXPECT_EQ(a.samplers[1].times, t.scene.animations[0].samplers[1].times);
    for (std::size_t i = 0; i < a.samplers[1].values.size(); ++i)
      EXPECT_NEAR(a.samplers[1].values[i], t.scene.animations[0].samplers[1].values[i], 1e-7);
  }
  expect_no_temporaries(dir);
}

TEST(GltfWriter, WritesTheSkinsOfASceneBuiltInCode) {
  testing::ThreeJoints t = testing::three_joints();
  // Inverse bind matrices: inverse rest transforms, so not identity.
  t.scene.skins[0].inverse_bind_matrices = {compose_trs(Vec3(0, -1, 0), Quat(), Vec3(1.0)),
                                            compose_trs(Vec3(0, -1.5, 0), Quat(), Vec3(1.0)),
                                            compose_trs(Vec3(0.25, -1.5, 0), Quat(), Vec3(1.0))};
  TempDir dir;
  write_ok(code_asset(t.scene), dir / "skinned.glb");
  Asset back = read_ok(dir / "skinned.glb");
  ASSERT_EQ(back.scene.skins.size(), 1u) << "the skin of a scene built in code was not written";
  EXPECT_EQ(back.scene.skins[0].name, "three_joint_skin");
  EXPECT_EQ(back.scene.skins[0].joints, t.scene.skins[0].joints);
  EXPECT_TRUE(back.scene.skins[0].inverse_bind_matrices == t.scene.skins[0].inverse_bind_matrices);
}

TEST(GltfWriter, WritesAMatrixNodeOfASceneBuiltInCode) {
  testing::SceneBuilder b;
  const Mat4 m = compose_trs(Vec3(1, 2, 3), testing::quat_about_z(0.5), Vec3(2, 2, 2));
  NodeId root = b.node("root");
  b.matrix_node("matrix_child", root, m);
  Asset asset = code_asset(b.build());
  TempDir dir;
  write_ok(asset, dir / "matrix.gltf");
  Asset back = read_ok(dir / "matrix.gltf");
  ASSERT_EQ(back.scene.nodes.size(), 2u);
  ASSERT_TRUE(back.scene.nodes[1].matrix.has_value());
  EXPECT_TRUE(*back.scene.nodes[1].matrix == m);
  EXPECT_NEAR(back.scene.nodes[1].translation.y, 2.0, 1e-12);
  EXPECT_NEAR(back.scene.nodes[1].scale.x, 2.0, 1e-12);
}

TEST(GltfWriter, WritesAnEmptySceneBuiltInCode) {
  TempDir dir;
  write_ok(code_asset(Scene{}), dir / "empty.glb");
  Asset back = read_ok(dir / "empty.glb");
  EXPECT_TRUE(back.scene.nodes.empty());
  EXPECT_TRUE(back.scene.animations.empty());
}

// ---------------------------------------------------------------------------------------------
// Changes outside animations

TEST(GltfWriter, WritesAChangedRestTransform) {
  TempDir dir;
  Asset asset = read_ok(kFixtures / "two_bone_arm.gltf");
  asset.scene.nodes[4].translation = Vec3(0.5, 1.5, 0.25);  // hand_target moved
  asset.scene.nodes[1].rotation = testing::quat_about_z(0.5);
  asset.scene.nodes[2].name = "wrist";
  for (const char* name : {"moved.glb", "moved.gltf"}) {
    SCOPED_TRACE(name);
    write_ok(asset, dir / name);
    Asset back = read_ok(dir / name);
    EXPECT_EQ(back.scene.nodes.at(4).translation, Vec3(0.5, 1.5, 0.25))
        << "a change to a node of a read scene was silently dropped";
    EXPECT_TRUE(same_rotation(back.scene.nodes.at(1).rotation, testing::quat_about_z(0.5), 1e-15));
    EXPECT_EQ(back.scene.nodes.at(1).translation, asset.scene.nodes[1].translation);
    EXPECT_EQ(back.scene.nodes.at(2).name, "wrist");
    EXPECT_EQ(back.scene.nodes.at(0).translation, asset.scene.nodes[0].translation);
  }
}

TEST(GltfWriter, WritesTheTrsOfAMatrixNodeWhoseTransformChanged) {
  TempDir dir;
  Asset asset = read_ok(kFixtures / "no_skeleton.gltf");
  Node& toe = asset.scene.nodes.at(1);
  ASSERT_TRUE(toe.matrix.has_value());
  toe.translation = Vec3(0, -7, 12);  // a stage moves the toe; the matrix is stale now
  write_ok(asset, dir / "toe.glb");
  Asset back = read_ok(dir / "toe.glb");
  const Node& written = back.scene.nodes.at(1);
  EXPECT_FALSE(written.matrix.has_value());
  EXPECT_EQ(written.translation, Vec3(0, -7, 12));
  EXPECT_EQ(written.rotation, toe.rotation);
}

TEST(GltfWriter, WritesANodeAddedToAReadScene) {
  // A stage adds a node (an IK target under the shoulder) and animates it.
  TempDir dir;
  Asset asset = read_ok(kFixtures / "two_bone_arm.gltf");
  Scene& scene = asset.scene;
  Node target;
  target.name = "elbow_target";
  target.parent = NodeId(0);
  target.translation = Vec3(0.25, 0.5, 0);
  scene.nodes.push_back(target);
  const NodeId added(static_cast<std::int32_t>(scene.nodes.size() - 1));
  scene.nodes[0].children.push_back(added);
  testing::SceneBuilder::channel(scene.animations.at(0), added, Path::translation,
                                 testing::linear({0, 1}, {0.25, 0.5, 0, 0.5, 0.5, 0}, 3));
  auto report = write_gltf(asset, dir / "added.glb");
  ASSERT_TRUE(report.has_value()) << report.error().message();
  auto back = read_gltf(dir / "added.glb");
  ASSERT_TRUE(back.has_value()) << "the writer wrote a file it cannot read: "
                                << back.error().message();
  ASSERT_EQ(back->scene.nodes.size(), 6u);
  EXPECT_EQ(back->scene.nodes[5].name, "elbow_target");
  EXPECT_EQ(back->scene.nodes[5].parent, NodeId(0));
  EXPECT_EQ(back->scene.nodes[5].translation, Vec3(0.25, 0.5, 0));
  EXPECT_EQ(back->scene.animations.at(0).channels.back().node, added);
}

TEST(GltfWriter, WritesChangedInverseBindMatricesOfAReadScene) {
  TempDir dir;
  Asset asset = read_ok(kFixtures / "two_bone_arm.gltf");
  // A stage re-binds the skin: new inverse bind matrices (float-representable values).
  for (Mat4& m : asset.scene.skins.at(0).inverse_bind_matrices) m[3] = Vec4(0.5, -1.5, 0.25, 1);
  write_ok(asset, dir / "rebound.glb");
  Asset back = read_ok(dir / "rebound.glb");
  ASSERT_EQ(back.scene.skins.size(), 1u);
  EXPECT_TRUE(back.scene.skins[0].inverse_bind_matrices ==
              asset.scene.skins[0].inverse_bind_matrices)
      << "a change to a skin of a read scene was silently dropped";
}

// ---------------------------------------------------------------------------------------------
// Failures and atomicity

TEST(GltfWriter, RefusesAnUnknownExtension) {
  TempDir dir;
  Asset asset = read_ok(kFixtures / "step.gltf");
  auto result = write_gltf(asset, dir / "out.obj");
  ASSERT_FALSE(result.has_value());
  EXPECT_NE(result.error().message().find("out.obj"), std::string::npos)
      << result.error().message();
  EXPECT_TRUE(dir.entries().empty());
}

TEST(GltfWriter, FailsInAMissingDirectoryAndLeavesNothing) {
  TempDir dir;
  Asset asset = read_ok(kFixtures / "step.gltf");
  for (const char* name : {"out.glb", "out.gltf"}) {
    SCOPED_TRACE(name);
    const std::filesystem::path out = dir / "missing" / name;
    auto result = write_gltf(asset, out);
    ASSERT_FALSE(result.has_value());
    // The message names the file it could not create (the .gltf or its .bin) in that folder.
    EXPECT_NE(result.error().message().find((dir / "missing").string()), std::string::npos)
        << result.error().message();
    EXPECT_TRUE(dir.entries().empty()) << "left behind: " << dir.entries().front();
  }
}

TEST(GltfWriter, ReplacesAnExistingFileWhole) {
  TempDir dir;
  write_ok(read_ok(kFixtures / "two_bone_arm.gltf"), dir / "out.glb");
  Asset step = read_ok(kFixtures / "step.gltf");
  write_ok(step, dir / "out.glb");
  Asset back = read_ok(dir / "out.glb");
  expect_scenes_equal(step.scene, back.scene);
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"out.glb"}));
}

TEST(GltfWriter, WritesAGltfAndItsBinAndNothingElse) {
  TempDir dir;
  write_ok(read_ok(kFixtures / "sparse.gltf"), dir / "out.gltf");
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"out.bin", "out.gltf"}));
}

TEST(GltfWriter, FailedGltfWriteLeavesNoImageCopyBehind) {
  TempDir dir;
  std::filesystem::create_directories(dir / "out.gltf" / "occupied");
  auto result = write_gltf(read_ok(kCorpus / "MorphStressTest" / "MorphStressTest.gltf"), dir / "out.gltf");
  ASSERT_FALSE(result.has_value());
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"out.gltf", "out.gltf/occupied"}));
}

TEST(GltfWriter, FailedGltfWriteLeavesNoBinBehind) {
  // The .gltf cannot be renamed into place (a folder has its name), so the write fails; the
  // .bin that belongs to it must not be left behind either (gltf_writer.h: "a failed write
  // leaves no file behind").
  TempDir dir;
  std::filesystem::create_directories(dir / "out.gltf" / "occupied");
  auto result = write_gltf(read_ok(kFixtures / "step.gltf"), dir / "out.gltf");
  ASSERT_FALSE(result.has_value());
  EXPECT_FALSE(std::filesystem::exists(dir / "out.bin")) << "a .bin without its .gltf was left";
  expect_no_temporaries(dir);
}

}  // namespace
}  // namespace skelpipe::io
