// The reader on every asset of the shared third-party corpus (../shared/corpus, MANIFEST.md),
// checked against the statistics manifest.json lists for each asset.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "skelpipe/io/gltf_reader.h"

#include "support/corpus.h"

namespace skelpipe::io {
namespace {

using nlohmann::json;

const std::filesystem::path& kCorpus = skelpipe::testing::corpus_dir();
using skelpipe::testing::corpus_main_file;
using skelpipe::testing::corpus_manifest;

// Each asset is read once per test binary run.
const Asset& corpus_asset(const std::string& name) {
  static std::map<std::string, Asset> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    auto read = read_gltf(corpus_main_file(name));
    if (!read) ADD_FAILURE() << name << ": " << read.error().message();
    it = cache.emplace(name, read ? std::move(*read) : Asset{}).first;
  }
  return it->second;
}

TEST(Corpus, ListsTheAssetsOnDisk) {
  ASSERT_TRUE(corpus_manifest().contains("assets"));
  // Every glTF/GLB file in the corpus is some asset's main file: none is left out of the tests.
  std::set<std::filesystem::path> listed;
  for (const json& a : corpus_manifest()["assets"]) {
    listed.insert(corpus_main_file(a["name"].get<std::string>()));
    EXPECT_TRUE(std::filesystem::is_regular_file(corpus_main_file(a["name"].get<std::string>())))
        << a["name"];
  }
  for (const auto& dir : std::filesystem::directory_iterator(kCorpus)) {
    if (!dir.is_directory() || dir.path().filename().string().starts_with("_")) continue;
    for (const auto& f : std::filesystem::directory_iterator(dir.path()))
      if (f.path().extension() == ".gltf" || f.path().extension() == ".glb") {
        EXPECT_TRUE(listed.count(f.path())) << f.path() << " is not a main file in manifest.json";
      }
  }
}

TEST(Corpus, EveryAssetLoadsWithTheManifestsCounts) {
  ASSERT_GT(corpus_manifest()["assets"].size(), 0u);
  for (const json& entry : corpus_manifest()["assets"]) {
    const std::string name = entry["name"];
    SCOPED_TRACE(name);
    const Asset& asset = corpus_asset(name);
    ASSERT_NE(asset.source, nullptr) << "did not load";
    const json& stats = entry["stats"];
    EXPECT_EQ(asset.scene.nodes.size(), stats["nodes"].get<std::size_t>());
    ASSERT_EQ(asset.scene.skins.size(), stats["skins"].size());
    for (std::size_t i = 0; i < asset.scene.skins.size(); ++i)
      EXPECT_EQ(asset.scene.skins[i].joints.size(), stats["skins"][i]["joints"].get<std::size_t>())
          << "skin " << i;
    ASSERT_EQ(asset.scene.animations.size(), stats["animations"].size());
    for (std::size_t i = 0; i < asset.scene.animations.size(); ++i) {
      const Animation& a = asset.scene.animations[i];
      const json& want = stats["animations"][i];
      EXPECT_EQ(a.source_index, static_cast<int>(i));
      // The manifest calls an unnamed animation "animation_<index>".
      EXPECT_EQ(a.name.empty() ? "animation_" + std::to_string(i) : a.name,
                want["name"].get<std::string>());
      // Every channel is either modeled or passed through; none is lost.
      EXPECT_EQ(a.channels.size() +
                    static_cast<std::size_t>(passthrough_channel_count(asset, static_cast<int>(i))),
                want["channels"].get<std::size_t>())
          << "animation " << i;
      if (!a.channels.empty()) {  // a pointer-only clip has no modeled keys
        EXPECT_NEAR(a.start_time(), want["start_s"].get<double>(), 1e-4) << "animation " << i;
        EXPECT_NEAR(a.end_time(), want["end_s"].get<double>(), 1e-4) << "animation " << i;
      }
      for (const Sampler& s : a.samplers) {
        ASSERT_GT(s.key_count(), 0u);
        EXPECT_EQ(s.values.size(), s.key_count() * s.stride());
      }
    }
  }
}

TEST(Corpus, AnimationPointerKeepsItsPointerChannelsAsPassThrough) {
  const Asset& asset = corpus_asset("AnimationPointer");
  ASSERT_EQ(asset.scene.animations.size(), 1u);
  EXPECT_GT(passthrough_channel_count(asset, 0), 0);
  // Its one animation targets properties only through KHR_animation_pointer.
  EXPECT_EQ(asset.scene.animations[0].channels.size(), 0u);
  EXPECT_EQ(passthrough_channel_count(asset, 0), 70);
  EXPECT_EQ(passthrough_channel_count(asset, 1), 0);  // no such animation
  EXPECT_EQ(passthrough_channel_count(asset, -1), 0);
}

TEST(Corpus, FoxHasSurveyWalkAndRun) {
  for (const char* name : {"Fox", "Fox_gltfpack"}) {
    SCOPED_TRACE(name);
    const Asset& asset = corpus_asset(name);
    ASSERT_EQ(asset.scene.animations.size(), 3u);
    EXPECT_EQ(asset.scene.animations[0].name, "Survey");
    EXPECT_EQ(asset.scene.animations[1].name, "Walk");
    EXPECT_EQ(asset.scene.animations[2].name, "Run");
    ASSERT_EQ(asset.scene.skins.size(), 1u);
    EXPECT_EQ(asset.scene.skins[0].joints.size(), 24u);
  }
}

TEST(Corpus, Cmu0101Has31Joints) {
  for (const char* name : {"CMU_01_01", "CMU_01_01_gltfpack"}) {
    SCOPED_TRACE(name);
    const Asset& asset = corpus_asset(name);
    ASSERT_EQ(asset.scene.skins.size(), 1u);
    EXPECT_EQ(asset.scene.skins[0].joints.size(), 31u);
    ASSERT_EQ(asset.scene.animations.size(), 1u);
    EXPECT_EQ(asset.scene.animations[0].name, "01_01_hops");
  }
}

TEST(Corpus, QuantizedAnimationOutputsDecodeToUnitRotations) {
  // gltfpack stores rotations as normalized SHORT; decoded and normalised they must be unit.
  for (const char* name : {"Fox_gltfpack", "CMU_01_01_gltfpack"}) {
    SCOPED_TRACE(name);
    const Asset& asset = corpus_asset(name);
    int rotation_channels = 0;
    for (const Animation& a : asset.scene.animations)
      for (const Channel& c : a.channels) {
        if (c.path != Path::rotation) continue;
        ++rotation_channels;
        const Sampler& s = a.samplers[static_cast<std::size_t>(c.sampler)];
        for (std::size_t k = 0; k < s.key_count(); ++k) {
          std::span<const double> q = s.value(k);
          ASSERT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-12);
        }
      }
    EXPECT_GT(rotation_channels, 0);
  }
}

TEST(Corpus, InterpolationTestHasEveryInterpolation) {
  const Asset& asset = corpus_asset("InterpolationTest");
  std::set<Interpolation> seen;
  for (const Animation& a : asset.scene.animations)
    for (const Sampler& s : a.samplers) seen.insert(s.interpolation);
  EXPECT_EQ(seen, (std::set<Interpolation>{Interpolation::step, Interpolation::linear,
                                           Interpolation::cubic_spline}));
}

}  // namespace
}  // namespace skelpipe::io
