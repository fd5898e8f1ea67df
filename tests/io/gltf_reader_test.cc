// The reader on the hand-made fixtures (fixtures/README.md). Expected values come from what
// fixtures/make_fixtures.py stores, derived by hand here; float data is compared as float32.
#include "skelpipe/io/gltf_reader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "io/accessor.h"
#include "io/as_read.h"
#include "io/source_document.h"
#include "skelpipe/sample/pose.h"
#include "support/file_bytes.h"

namespace skelpipe::io {
namespace {

const std::filesystem::path kFixtures = SKELPIPE_FIXTURES_DIR;
const std::filesystem::path kCorpus = SKELPIPE_CORPUS_DIR;

using skelpipe::testing::file_bytes;

std::uint32_t read_u32(const std::string& bytes, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, bytes.data() + at, 4);
  return v;
}

Asset load(const std::string& name) {
  auto asset = read_gltf(kFixtures / name);
  if (!asset) ADD_FAILURE() << name << ": " << asset.error().message();
  return asset ? std::move(*asset) : Asset{};
}

std::size_t at(NodeId id) { return static_cast<std::size_t>(id.value); }

// Equal as float32: the file stores floats, the fixture script computed the value in double.
void expect_f32(double got, double want, const std::string& what) {
  EXPECT_EQ(static_cast<float>(got), static_cast<float>(want))
      << what << ": got " << got << ", want " << want;
}

void expect_f32_all(const std::vector<double>& got, const std::vector<double>& want,
                    const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t i = 0; i < got.size(); ++i)
    expect_f32(got[i], want[i], what + "[" + std::to_string(i) + "]");
}

// Rotation keys are normalised on reading (scene.h), which moves float32 data by up to ~1e-7.
void expect_near_all(const std::vector<double>& got, const std::vector<double>& want, double tol,
                     const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t i = 0; i < got.size(); ++i)
    EXPECT_NEAR(got[i], want[i], tol) << what << "[" << i << "]";
}

std::vector<double> flat(const std::vector<std::array<double, 3>>& v) {
  std::vector<double> out;
  for (const auto& e : v) out.insert(out.end(), e.begin(), e.end());
  return out;
}

std::vector<double> quat_about(int axis, double angle) {
  std::vector<double> q = {0, 0, 0, std::cos(angle / 2)};
  q[static_cast<std::size_t>(axis)] = std::sin(angle / 2);
  return q;
}

// Within tol component-wise, up to sign.
bool same_up_to_sign(std::span<const double> got, const std::vector<double>& want, double tol) {
  double plus = 0, minus = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    plus = std::max(plus, std::abs(got[i] - want[i]));
    minus = std::max(minus, std::abs(got[i] + want[i]));
  }
  return std::min(plus, minus) <= tol;
}

DecodedAccessor accessor(const Asset& asset, int index) {
  auto decoded = read_accessor(*asset.source, index, "test");
  if (!decoded) {
    ADD_FAILURE() << decoded.error().message();
    return {};
  }
  return *decoded;
}

Mat4 rest_world(const Scene& scene, NodeId node) {
  PoseSampler rest(scene, nullptr);
  Pose pose;
  rest.sample(0, pose);
  std::vector<Mat4> world;
  rest.world_transforms(pose, world);
  return world[at(node)];
}

// ---------------------------------------------------------------------------------------------

TEST(GltfReader, ReadsEveryFixtureWithoutPassThroughChannels) {
  for (const char* name :
       {"two_bone_arm.gltf", "strided.gltf", "sparse.gltf", "normalized_rotation.gltf",
        "cubic_spline.gltf", "no_skeleton.gltf", "step.gltf"}) {
    SCOPED_TRACE(name);
    Asset asset = load(name);
    ASSERT_NE(asset.source, nullptr);
    EXPECT_EQ(asset.path, kFixtures / name);
    ASSERT_EQ(asset.scene.animations.size(), 1u);
    EXPECT_EQ(asset.scene.animations[0].source_index, 0);
    EXPECT_EQ(passthrough_channel_count(asset, 0), 0);
    EXPECT_EQ(asset.scene.skins.size(), 1u);
  }
}

TEST(GltfReader, SamplersOfOneInputAccessorShareTheirKeyTimes) {
  Asset arm = load("two_bone_arm.gltf");  // four samplers, one input accessor
  const Animation& a = arm.scene.animations.at(0);
  ASSERT_EQ(a.samplers.size(), 4u);
  for (const Sampler& s : a.samplers) EXPECT_TRUE(s.times.shares_with(a.samplers[0].times));
  Asset step = load("step.gltf");  // channels with their own inputs
  const Animation& b = step.scene.animations.at(0);
  ASSERT_GE(b.samplers.size(), 2u);
  EXPECT_FALSE(b.samplers[0].times.shares_with(b.samplers[1].times));
}

TEST(GltfReader, ReadsAGlbBinChunkInPlace) {
  // tinygltf is not given the BIN chunk to copy: the document's buffer 0 lies in the file's bytes,
  // and decodes to what a copy of the file decodes to.
  auto asset = read_gltf(kCorpus / "CMU_01_01" / "CMU_01_01.glb");
  ASSERT_TRUE(asset) << asset.error().message();
  const SourceDocument& doc = *asset->source;
  ASSERT_EQ(doc.buffers.size(), 1u);
  EXPECT_TRUE(doc.model.buffers.at(0).data.empty());
  ASSERT_NE(doc.file, nullptr);
  const std::string bytes = file_bytes(kCorpus / "CMU_01_01" / "CMU_01_01.glb");
  const std::size_t chunk = 20 + ((read_u32(bytes, 12) + 3u) & ~3u) + 8;
  ASSERT_EQ(doc.json["buffers"][0]["byteLength"].get<std::size_t>(), doc.buffers[0].size());
  ASSERT_LE(chunk + doc.buffers[0].size(), bytes.size());
  EXPECT_TRUE(std::equal(doc.buffers[0].begin(), doc.buffers[0].end(),
                         reinterpret_cast<const unsigned char*>(bytes.data()) + chunk));
}

TEST(GltfReader, InverseBindMatricesInvertTheRestWorldTransforms) {
  // make_fixtures.py: ibm = inverse(rest world); normalized_rotation folds the 1/1000 position
  // dequantization in, so there world * ibm = diag(0.001, 0.001, 0.001, 1).
  for (const char* name :
       {"two_bone_arm.gltf", "strided.gltf", "sparse.gltf", "normalized_rotation.gltf",
        "cubic_spline.gltf", "no_skeleton.gltf", "step.gltf"}) {
    SCOPED_TRACE(name);
    Asset asset = load(name);
    const double unit = std::string(name) == "normalized_rotation.gltf" ? 0.001 : 1.0;
    const Mat4 want(unit, 0, 0, 0, 0, unit, 0, 0, 0, 0, unit, 0, 0, 0, 0, 1);
    const Skin& skin = asset.scene.skins.at(0);
    ASSERT_EQ(skin.inverse_bind_matrices.size(), skin.joints.size());
    for (std::size_t j = 0; j < skin.joints.size(); ++j) {
      const Mat4 product = rest_world(asset.scene, skin.joints[j]) * skin.inverse_bind_matrices[j];
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
          EXPECT_NEAR(product[c][r], want[c][r], 2e-5)
              << "joint " << j << " [" << c << "][" << r << "]";
    }
  }
}

// --- two_bone_arm.gltf

TEST(GltfReader, ReadsTheTwoBoneArm) {
  Asset asset = load("two_bone_arm.gltf");
  const Scene& s = asset.scene;
  ASSERT_EQ(s.nodes.size(), 5u);
  EXPECT_EQ(s.nodes[0].name, "shoulder");
  EXPECT_EQ(s.nodes[1].name, "elbow");
  EXPECT_EQ(s.nodes[2].name, "hand");
  EXPECT_EQ(s.nodes[4].name, "hand_target");
  EXPECT_EQ(s.nodes[1].parent, NodeId(0));
  EXPECT_EQ(s.nodes[2].parent, NodeId(1));
  EXPECT_FALSE(s.nodes[4].parent.valid());
  EXPECT_EQ(s.nodes[3].mesh, 0);
  EXPECT_EQ(s.nodes[3].skin, 0);
  EXPECT_EQ(s.nodes[4].mesh, -1);
  EXPECT_EQ(s.nodes[0].translation, Vec3(0, 1.5, 0));
  EXPECT_TRUE(same_up_to_sign(std::vector<double>{s.nodes[1].rotation.x, s.nodes[1].rotation.y,
                                                  s.nodes[1].rotation.z, s.nodes[1].rotation.w},
                              quat_about(2, 0.3), 1e-15));
  EXPECT_FALSE(s.nodes[1].matrix.has_value());
  EXPECT_EQ(s.skins[0].skeleton, NodeId(0));
  EXPECT_EQ(s.skins[0].joints, (std::vector<NodeId>{NodeId(0), NodeId(1), NodeId(2)}));
  ASSERT_EQ(s.scenes.size(), 1u);
  EXPECT_EQ(s.scenes[0], (std::vector<NodeId>{NodeId(0), NodeId(3), NodeId(4)}));
  EXPECT_EQ(s.default_scene, 0);

  const Animation& wave = s.animations[0];
  EXPECT_EQ(wave.name, "wave");
  ASSERT_EQ(wave.channels.size(), 4u);
  EXPECT_EQ(wave.channels[0], (Channel{NodeId(0), Path::rotation, 0}));
  EXPECT_EQ(wave.channels[1], (Channel{NodeId(0), Path::translation, 1}));
  EXPECT_EQ(wave.channels[2], (Channel{NodeId(1), Path::rotation, 2}));
  EXPECT_EQ(wave.channels[3], (Channel{NodeId(2), Path::rotation, 3}));
  ASSERT_EQ(wave.samplers.size(), 4u);
  for (const Sampler& sampler : wave.samplers) {
    EXPECT_EQ(sampler.interpolation, Interpolation::linear);
    ASSERT_EQ(sampler.key_count(), 31u);
    for (std::size_t k = 0; k < 31; ++k)
      expect_f32(sampler.times[k], static_cast<double>(k) / 30.0, "time");
  }
  EXPECT_EQ(wave.start_time(), 0.0);
  EXPECT_EQ(wave.end_time(), 1.0);
  // Elbow at t = 0.5: 0.3 + 0.5 (1 - cos(2 tau 0.5)) = 0.3 rad about Z.
  expect_near_all({wave.samplers[2].value(15).begin(), wave.samplers[2].value(15).end()},
                  quat_about(2, 0.3), 1e-7, "elbow key 15");
}

// --- strided.gltf

TEST(GltfReader, DecodesStridedVertexAttributes) {
  Asset asset = load("strided.gltf");
  // Rings (centre y, JOINTS_0, WEIGHTS_0): root 1.0, bone middle 1.2, mid 1.4, middle 1.55,
  // tip 1.7, past the tip 1.85; two vertices per ring at x = -0.04, +0.04.
  const std::array<double, 6> ring_y = {1.0, 1.2, 1.4, 1.55, 1.7, 1.85};
  const std::array<std::array<double, 4>, 6> joints = {
      {{0, 0, 0, 0}, {0, 0, 0, 0}, {0, 1, 0, 0}, {1, 0, 0, 0}, {1, 2, 0, 0}, {2, 0, 0, 0}}};
  const std::array<std::array<double, 4>, 6> weights = {
      {{1, 0, 0, 0}, {1, 0, 0, 0}, {0.5, 0.5, 0, 0}, {1, 0, 0, 0}, {0.5, 0.5, 0, 0}, {1, 0, 0, 0}}};
  std::vector<double> position, normal, joint, weight;
  for (std::size_t r = 0; r < 6; ++r)
    for (double side : {-0.04, 0.04}) {
      position.insert(position.end(), {side, ring_y[r], 0.0});
      normal.insert(normal.end(), {0.0, 0.0, -1.0});  // cross(+Y, +X)
      joint.insert(joint.end(), joints[r].begin(), joints[r].end());
      weight.insert(weight.end(), weights[r].begin(), weights[r].end());
    }
  DecodedAccessor p = accessor(asset, 1), n = accessor(asset, 2), j = accessor(asset, 3),
                  w = accessor(asset, 4);
  EXPECT_EQ(p.count, 12u);
  EXPECT_EQ(p.components, 3);
  EXPECT_EQ(j.component_type, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE);
  EXPECT_EQ(w.components, 4);
  expect_f32_all(p.values, position, "POSITION");
  expect_f32_all(n.values, normal, "NORMAL");
  EXPECT_EQ(j.values, joint);  // small integers: exact
  expect_f32_all(w.values, weight, "WEIGHTS_0");
}

TEST(GltfReader, ReadsAccessorsAtNonZeroOffsetsInSharedViews) {
  Asset asset = load("strided.gltf");
  const Animation& sway = asset.scene.animations[0];
  ASSERT_EQ(sway.samplers.size(), 3u);
  // Sampler order follows the channels: tip translation, tip scale, mid rotation.
  EXPECT_EQ(sway.channels[0], (Channel{NodeId(2), Path::translation, 0}));
  EXPECT_EQ(sway.channels[1], (Channel{NodeId(2), Path::scale, 1}));
  EXPECT_EQ(sway.channels[2], (Channel{NodeId(1), Path::rotation, 2}));
  EXPECT_EQ(sway.samplers[0].times, (std::vector<double>{0, 0.5, 1, 1.5, 2}));
  EXPECT_EQ(sway.samplers[1].times, (std::vector<double>{0, 1, 2}));  // byteOffset 20
  EXPECT_EQ(sway.samplers[2].times, sway.samplers[0].times);
  expect_f32_all(sway.samplers[0].values,
                 flat({{0, 0.3, 0}, {0.05, 0.3, 0}, {0, 0.35, 0}, {-0.05, 0.3, 0}, {0, 0.3, 0}}),
                 "tip translation");
  expect_f32_all(sway.samplers[1].values, flat({{1, 1, 1}, {1.5, 1, 1.5}, {1, 1, 1}}), "tip scale");
  std::vector<double> rotation;
  for (double a : {0.0, 0.4, -0.2, 0.4, 0.0})
    for (double c : quat_about(0, a)) rotation.push_back(c);
  expect_near_all(sway.samplers[2].values, rotation, 1e-7, "mid rotation");
}

// --- sparse.gltf

TEST(GltfReader, AppliesSparseSubstitutionOverABaseBufferView) {
  Asset asset = load("sparse.gltf");
  const Animation& a = asset.scene.animations[0];
  ASSERT_EQ(a.channels.size(), 3u);
  EXPECT_EQ(a.channels[0], (Channel{NodeId(1), Path::translation, 0}));
  // tip.translation: (0, 0.5, 0) eight times, keys 3 and 4 replaced.
  std::vector<std::array<double, 3>> want(8, {0, 0.5, 0});
  want[3] = {0.1, 0.5, 0};
  want[4] = {0.1, 0.6, 0};
  expect_f32_all(a.samplers[0].values, flat(want), "tip translation");
  EXPECT_TRUE(accessor(asset, 8).sparse);
}

TEST(GltfReader, AppliesSparseSubstitutionWithoutBufferView) {
  Asset asset = load("sparse.gltf");
  const Animation& a = asset.scene.animations[0];
  EXPECT_EQ(a.channels[1], (Channel{NodeId(0), Path::translation, 1}));
  // root.translation: zeros, keys 2 and 5 set (UNSIGNED_SHORT indices at byteOffset 24).
  std::vector<std::array<double, 3>> want(8, {0, 0, 0});
  want[2] = {0, 0.2, 0};
  want[5] = {0.3, 0, -0.1};
  expect_f32_all(a.samplers[1].values, flat(want), "root translation");
  // Morph weights of sparse_mesh: zeros, keys 1..3 = 0.5, 1.0, 0.25.
  EXPECT_EQ(a.channels[2], (Channel{NodeId(2), Path::weights, 2}));
  EXPECT_EQ(a.samplers[2].components, 1);
  EXPECT_EQ(a.samplers[2].values, (std::vector<double>{0, 0.5, 1.0, 0.25, 0, 0, 0, 0}));
}

TEST(GltfReader, DecodesASparseMorphTargetWithoutBufferView) {
  Asset asset = load("sparse.gltf");
  EXPECT_EQ(asset.scene.nodes[2].morph_target_count, 1);
  EXPECT_EQ(asset.scene.nodes[2].weights, (std::vector<double>{0.0}));
  DecodedAccessor bulge = accessor(asset, 1);
  EXPECT_TRUE(bulge.sparse);
  EXPECT_EQ(bulge.count, 8u);
  std::vector<std::array<double, 3>> want(8, {0, 0, 0});
  want[4] = {-0.05, 0, 0.02};
  want[5] = {0.05, 0, 0.02};
  want[7] = {0, 0.1, 0};
  expect_f32_all(bulge.values, flat(want), "bulge POSITION");
}

TEST(GltfReader, DescribesSparseAndNormalizedAccessors) {
  Asset sparse = load("sparse.gltf");
  std::vector<AccessorInfo> info = describe_accessors(sparse);
  ASSERT_EQ(info.size(), 11u);
  for (int i : {1, 8, 9, 10}) EXPECT_TRUE(info[static_cast<std::size_t>(i)].sparse) << i;
  for (int i : {0, 2, 7}) EXPECT_FALSE(info[static_cast<std::size_t>(i)].sparse) << i;
  EXPECT_EQ(info[0].type, "MAT4");
  EXPECT_EQ(info[1].type, "VEC3");
  EXPECT_EQ(info[10].type, "SCALAR");
  EXPECT_EQ(info[10].component_type, "FLOAT");

  Asset quantized = load("normalized_rotation.gltf");
  info = describe_accessors(quantized);
  ASSERT_EQ(info.size(), 9u);
  EXPECT_EQ(info[7].component_type, "SHORT");
  EXPECT_TRUE(info[7].normalized);
  EXPECT_EQ(info[7].type, "VEC4");
  EXPECT_EQ(info[7].count, 5u);
  EXPECT_EQ(info[8].component_type, "BYTE");
  EXPECT_TRUE(info[8].normalized);
  EXPECT_FALSE(info[1].normalized);  // POSITION: SHORT, not normalized
}

TEST(GltfReader, CountsAccessorBytesWithSparseParts) {
  Asset asset = load("sparse.gltf");
  // count x element size for a bufferView, plus count x (element + index) of the sparse part.
  EXPECT_EQ(accessor_bytes(asset, 7), 8u * 4);                  // times, dense
  EXPECT_EQ(accessor_bytes(asset, 8), 8u * 12 + 2 * (12 + 1));  // VEC3 base, UNSIGNED_BYTE indices
  EXPECT_EQ(accessor_bytes(asset, 9), 2u * (12 + 2));           // no base bufferView: zeros
  EXPECT_EQ(accessor_bytes(asset, 10), 3u * (4 + 1));
  EXPECT_EQ(accessor_bytes(asset, 11), 0u);  // out of range
  EXPECT_EQ(accessor_bytes(asset, -1), 0u);
  std::vector<ChannelInfo> channels = describe_channels(asset, 0);
  ASSERT_EQ(channels.size(), 3u);
  EXPECT_EQ(channels[0].bytes, 32u + 122);
  EXPECT_EQ(channels[1].bytes, 32u + 28);
  EXPECT_EQ(channels[2].bytes, 32u + 15);
  EXPECT_EQ(channels[2].path, "weights");
  EXPECT_EQ(channels[2].node, 2);
  EXPECT_TRUE(channels[2].modeled);
  EXPECT_EQ(channels[0].keys, 8u);
  EXPECT_EQ(channels[0].start, asset.scene.animations[0].start_time());
  EXPECT_EQ(channels[0].end, asset.scene.animations[0].end_time());
  EXPECT_TRUE(describe_channels(asset, 1).empty());
}

TEST(GltfReader, ClipTimesOfAModeledAnimationAreItsKeyRange) {
  Asset asset = load("sparse.gltf");
  const Animation& a = asset.scene.animations[0];
  ClipTimes t = clip_times(asset, a);
  EXPECT_TRUE(t.has_keys);
  EXPECT_EQ(t.start, a.start_time());
  EXPECT_EQ(t.end, a.end_time());
  EXPECT_EQ(t.duration(), a.duration());
  EXPECT_EQ(clip_key_times(asset, a), a.key_times());
  ClipTimes none = clip_times(Asset{}, Animation{});
  EXPECT_FALSE(none.has_keys);
  EXPECT_EQ(none.duration(), 0.0);
}

// --- normalized_rotation.gltf

// The raw integers of accessor `index` (tightly packed, as the fixture stores rotations).
template <typename Int>
std::vector<Int> raw_components(const Asset& asset, int index) {
  const tinygltf::Model& m = asset.source->model;
  const tinygltf::Accessor& a = m.accessors[static_cast<std::size_t>(index)];
  const tinygltf::BufferView& v = m.bufferViews[static_cast<std::size_t>(a.bufferView)];
  const unsigned char* p =
      asset.source->buffers[static_cast<std::size_t>(v.buffer)].data() + v.byteOffset + a.byteOffset;
  std::vector<Int> out(a.count * 4);
  std::memcpy(out.data(), p, out.size() * sizeof(Int));
  return out;
}

// Rotation keys of a STEP/LINEAR sampler are unit (scene.h): the decoded c / (2^(n-1) - 1), divided
// by its norm.
void expect_normalized_keys(const Sampler& s, const std::vector<double>& decoded) {
  ASSERT_EQ(s.values.size(), decoded.size());
  for (std::size_t k = 0; k < s.key_count(); ++k) {
    const double* d = decoded.data() + 4 * k;
    const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + d[3] * d[3]);
    for (std::size_t c = 0; c < 4; ++c)
      EXPECT_NEAR(s.values[4 * k + c], d[c] / n, 1e-15) << "key " << k << " component " << c;
  }
}

TEST(ReadAccessor, DecodesNormalizedShortsAsCOver32767AndMinus32768AsMinusOne) {
  Asset asset = load("normalized_rotation.gltf");
  DecodedAccessor upper = accessor(asset, 7);
  EXPECT_TRUE(upper.normalized);
  EXPECT_EQ(upper.component_type, TINYGLTF_COMPONENT_TYPE_SHORT);
  std::vector<std::int16_t> raw = raw_components<std::int16_t>(asset, 7);
  ASSERT_EQ(upper.values.size(), raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const double want = raw[i] == -32768 ? -1.0 : raw[i] / 32767.0;
    EXPECT_EQ(upper.values[i], want) << "component " << i << " (c = " << raw[i] << ")";
  }
  // Key 2 is stored as (-32768, 0, 0, 0): exactly -1, a 180-degree rotation about X.
  EXPECT_EQ(raw[8], -32768);
  EXPECT_EQ(upper.values[8], -1.0);
}

TEST(ReadAccessor, DecodesNormalizedBytesAsCOver127AndMinus128AsMinusOne) {
  Asset asset = load("normalized_rotation.gltf");
  DecodedAccessor tip = accessor(asset, 8);
  std::vector<std::int8_t> raw = raw_components<std::int8_t>(asset, 8);
  ASSERT_EQ(tip.values.size(), raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const double want = raw[i] == -128 ? -1.0 : raw[i] / 127.0;
    EXPECT_EQ(tip.values[i], want) << "component " << i << " (c = " << int{raw[i]} << ")";
  }
  EXPECT_EQ(raw[14], -128);  // key 3: (0, 0, -128, 0), 180 degrees about Z
  EXPECT_EQ(tip.values[14], -1.0);
}

TEST(GltfReader, ReadsNormalizedShortRotationKeysAsUnitQuaternions) {
  Asset asset = load("normalized_rotation.gltf");
  const Animation& bend = asset.scene.animations[0];
  EXPECT_EQ(bend.channels[0], (Channel{NodeId(1), Path::rotation, 0}));
  const Sampler& upper = bend.samplers[0];
  expect_normalized_keys(upper, accessor(asset, 7).values);
  EXPECT_EQ(upper.value(2)[0], -1.0);  // (-1, 0, 0, 0) is unit already: kept exactly
  EXPECT_EQ(upper.value(2)[3], 0.0);
  // The keys are the intended rotations about X to quantization precision (0.5 / 32767).
  const std::array<double, 5> angles = {0.0, 0.8, 0.0, 1.6, 0.4};
  for (std::size_t k : {0u, 1u, 3u, 4u})
    EXPECT_TRUE(same_up_to_sign(upper.value(k), quat_about(0, angles[k]), 1.0 / 32767)) << k;
}

TEST(GltfReader, ReadsNormalizedByteRotationKeysAsUnitQuaternions) {
  Asset asset = load("normalized_rotation.gltf");
  const Sampler& tip = asset.scene.animations[0].samplers[1];
  EXPECT_EQ(asset.scene.animations[0].channels[1], (Channel{NodeId(2), Path::rotation, 1}));
  expect_normalized_keys(tip, accessor(asset, 8).values);
  EXPECT_EQ(tip.value(3)[2], -1.0);
  const std::array<double, 5> angles = {0.0, -0.6, 1.2, 0.0, 0.3};
  for (std::size_t k : {0u, 1u, 2u, 4u})
    EXPECT_TRUE(same_up_to_sign(tip.value(k), quat_about(2, angles[k]), 1.0 / 127)) << k;
}

TEST(GltfReader, DecodesQuantizedVertexData) {
  Asset asset = load("normalized_rotation.gltf");
  // POSITION: SHORT millimetres, not normalized, stride 8: ring centres y = 0, 250, 500, 700, 900,
  // 1100 mm at x = -40, +40.
  DecodedAccessor p = accessor(asset, 1);
  ASSERT_EQ(p.values.size(), 36u);
  const std::array<double, 6> ring_y = {0, 250, 500, 700, 900, 1100};
  for (std::size_t r = 0; r < 6; ++r) {
    EXPECT_EQ(p.values[6 * r + 0], -40);
    EXPECT_EQ(p.values[6 * r + 1], ring_y[r]);
    EXPECT_EQ(p.values[6 * r + 3], 40);
  }
  // WEIGHTS_0: normalized UNSIGNED_BYTE summing to 255, so each vertex's weights sum to 1.
  DecodedAccessor w = accessor(asset, 4);
  for (std::size_t v = 0; v < 12; ++v)
    EXPECT_NEAR(w.values[4 * v] + w.values[4 * v + 1] + w.values[4 * v + 2] + w.values[4 * v + 3],
                1.0, 1e-12);
  // NORMAL: normalized BYTE, stride 4: (0, 0, -1) is stored as -127 -> exactly -1.
  DecodedAccessor n = accessor(asset, 2);
  for (std::size_t v = 0; v < 12; ++v) EXPECT_EQ(n.values[3 * v + 2], -1.0) << v;
}

// --- cubic_spline.gltf

TEST(GltfReader, KeepsTheCubicSplineLayout) {
  Asset asset = load("cubic_spline.gltf");
  const Animation& a = asset.scene.animations[0];
  ASSERT_EQ(a.samplers.size(), 3u);
  for (const Sampler& s : a.samplers) {
    EXPECT_EQ(s.interpolation, Interpolation::cubic_spline);
    EXPECT_EQ(s.times, (std::vector<double>{0, 0.25, 1.0, 1.5}));
  }
  // bone translation: (in, value, out) per key.
  const Sampler& t = a.samplers[0];
  EXPECT_EQ(a.channels[0], (Channel{NodeId(1), Path::translation, 0}));
  EXPECT_EQ(t.components, 3);
  EXPECT_EQ(t.stride(), 9u);
  ASSERT_EQ(t.values.size(), 36u);
  expect_f32_all({t.values.begin(), t.values.begin() + 9}, {0.3, 0, 0, 0, 0.6, 0, 0.2, 0.1, 0},
                 "key 0");
  expect_f32_all({t.value(1).begin(), t.value(1).end()}, {0.1, 0.65, 0}, "value 1");
  expect_f32_all({t.value(2).begin(), t.value(2).end()}, {-0.1, 0.6, 0.05}, "value 2");
  expect_f32_all({t.values.end() - 3, t.values.end()}, {0.5, 0.5, 0.5}, "last out-tangent");
  // root rotation: 4 components, values about Z at 0, 0.5, -0.3, 0.2 rad.
  const Sampler& r = a.samplers[1];
  EXPECT_EQ(a.channels[1], (Channel{NodeId(0), Path::rotation, 1}));
  ASSERT_EQ(r.values.size(), 48u);
  expect_f32_all({r.value(1).begin(), r.value(1).end()}, quat_about(2, 0.5), "rotation value 1");
  expect_f32_all({r.values.begin(), r.values.begin() + 4}, {0, 0, 0.3, -0.05}, "rotation in 0");
  // morph weights: two targets, so (in0, in1, v0, v1, out0, out1) per key.
  const Sampler& w = a.samplers[2];
  EXPECT_EQ(a.channels[2], (Channel{NodeId(2), Path::weights, 2}));
  EXPECT_EQ(w.components, 2);
  ASSERT_EQ(w.values.size(), 24u);
  expect_f32_all({w.value(1).begin(), w.value(1).end()}, {1.0, 0.2}, "weights value 1");
  expect_f32_all({w.values.begin() + 6, w.values.begin() + 12}, {2.0, 0.0, 1.0, 0.2, 1.0, 0.5},
                 "weights key 1");
  EXPECT_EQ(asset.scene.nodes[2].morph_target_count, 2);
  EXPECT_EQ(asset.scene.nodes[2].weights, (std::vector<double>{0.0, 0.0}));
}

// --- no_skeleton.gltf

TEST(GltfReader, ReadsASkinWithoutSkeletonAndJointsOutOfNodeOrder) {
  Asset asset = load("no_skeleton.gltf");
  const Scene& s = asset.scene;
  // nodes: 0 knee, 1 toe, 2 ankle, 3 hip, 4 armature, 5 leg_mesh (children stored first).
  ASSERT_EQ(s.nodes.size(), 6u);
  const Skin& skin = s.skins[0];
  EXPECT_FALSE(skin.skeleton.valid());
  EXPECT_EQ(skin.joints, (std::vector<NodeId>{NodeId(0), NodeId(3), NodeId(1), NodeId(2)}));
  EXPECT_EQ(skin.joint_node(JointId(1)), NodeId(3));  // JOINTS_0 value 1 is "hip", node 3
  EXPECT_EQ(s.nodes[0].parent, NodeId(3));
  EXPECT_EQ(s.nodes[1].parent, NodeId(2));
  EXPECT_EQ(s.nodes[2].parent, NodeId(0));
  EXPECT_EQ(s.nodes[3].parent, NodeId(4));
  EXPECT_FALSE(s.nodes[4].parent.valid());
  EXPECT_FALSE(s.nodes[5].parent.valid());
  EXPECT_EQ(s.nodes[4].children, (std::vector<NodeId>{NodeId(3)}));
  EXPECT_EQ(s.scenes.at(0), (std::vector<NodeId>{NodeId(4), NodeId(5)}));
}

TEST(GltfReader, KeepsAMatrixNodeAndItsDecomposition) {
  Asset asset = load("no_skeleton.gltf");
  const Node& toe = asset.scene.nodes[1];
  EXPECT_EQ(toe.name, "toe");
  ASSERT_TRUE(toe.matrix.has_value());
  // The matrix exactly as stored (column-major): T(0, -6, 12) * Rx(-0.35).
  const double c = std::cos(0.35), s = std::sin(0.35);
  const Mat4 want(1, 0, 0, 0, 0, c, -s, 0, 0, s, c, 0, 0, -6, 12, 1);
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row)
      EXPECT_NEAR((*toe.matrix)[col][row], want[col][row], 1e-15) << col << "," << row;
  EXPECT_NEAR(toe.translation.x, 0, 1e-12);
  EXPECT_NEAR(toe.translation.y, -6, 1e-12);
  EXPECT_NEAR(toe.translation.z, 12, 1e-12);
  EXPECT_TRUE(same_up_to_sign(
      std::vector<double>{toe.rotation.x, toe.rotation.y, toe.rotation.z, toe.rotation.w},
      quat_about(0, -0.35), 1e-12));
  EXPECT_NEAR(toe.scale.x, 1, 1e-12);
  EXPECT_NEAR(toe.scale.y, 1, 1e-12);
  EXPECT_NEAR(toe.scale.z, 1, 1e-12);
}

TEST(GltfReader, JointWorldTransformsIncludeTheNonJointRoot) {
  Asset asset = load("no_skeleton.gltf");
  // armature: T(1, 0, -2) * Ry(90 deg) * S(0.01); Ry(90) maps (x, y, z) to (z, y, -x).
  // hip at (10, 95, 0) in armature units: (1, 0, -2) + 0.01 (0, 95, -10) = (1, 0.95, -2.1).
  const Vec3 hip(rest_world(asset.scene, NodeId(3))[3]);
  EXPECT_NEAR(hip.x, 1.0, 1e-12);
  EXPECT_NEAR(hip.y, 0.95, 1e-12);
  EXPECT_NEAR(hip.z, -2.1, 1e-12);
  // knee: hip + Rz(0.1) (0, -42, 2) in armature units = (10 + 42 sin 0.1, 95 - 42 cos 0.1, 2).
  const double kx = 10 + 42 * std::sin(0.1), ky = 95 - 42 * std::cos(0.1), kz = 2;
  const Vec3 knee(rest_world(asset.scene, NodeId(0))[3]);
  EXPECT_NEAR(knee.x, 1 + 0.01 * kz, 1e-12);
  EXPECT_NEAR(knee.y, 0.01 * ky, 1e-12);
  EXPECT_NEAR(knee.z, -2 - 0.01 * kx, 1e-12);
}

// --- step.gltf

TEST(GltfReader, ReadsStepChannelsWithTheirOwnTimes) {
  Asset asset = load("step.gltf");
  const Animation& a = asset.scene.animations[0];
  ASSERT_EQ(a.samplers.size(), 3u);
  for (const Sampler& s : a.samplers) EXPECT_EQ(s.interpolation, Interpolation::step);
  expect_f32_all(a.samplers[0].times, {0.2, 0.35, 0.9, 1.0, 1.75}, "rotation times");
  expect_f32_all(a.samplers[1].times, {0.5, 0.6, 1.3}, "translation times");
  expect_f32_all(a.samplers[2].times, {0.8}, "scale times");
  EXPECT_EQ(a.channels[2], (Channel{NodeId(2), Path::scale, 2}));
  EXPECT_EQ(a.samplers[2].values, (std::vector<double>{1.5, 0.5, 1.5}));
  expect_f32(a.start_time(), 0.2, "start");
  EXPECT_EQ(a.end_time(), 1.75);
  EXPECT_EQ(a.key_times().size(), 9u);
}

// --- every fixture: the decoder's buffer-reusing form, and the fingerprints

constexpr const char* kEveryFixture[] = {"two_bone_arm.gltf", "strided.gltf",  "sparse.gltf",
                                         "normalized_rotation.gltf", "cubic_spline.gltf",
                                         "no_skeleton.gltf", "step.gltf"};

TEST(ReadAccessor, IntoAReusedBufferDecodesWhatAFreshDecodeDoes) {
  for (const char* name : kEveryFixture) {
    SCOPED_TRACE(name);
    Asset asset = load(name);
    ASSERT_NE(asset.source, nullptr);
    const tinygltf::Model& model = asset.source->model;
    DecodedAccessor reused;
    // Largest first, so that later accessors are decoded into a buffer with room to spare.
    for (int i = static_cast<int>(model.accessors.size()) - 1; i >= 0; --i) {
      SCOPED_TRACE("accessors[" + std::to_string(i) + "]");
      DecodedAccessor fresh = accessor(asset, i);
      ASSERT_TRUE(read_accessor(*asset.source, i, "test", reused));
      EXPECT_EQ(reused.values, fresh.values);
      EXPECT_EQ(reused.count, fresh.count);
      EXPECT_EQ(reused.components, fresh.components);
      EXPECT_EQ(reused.component_type, fresh.component_type);
      EXPECT_EQ(reused.normalized, fresh.normalized);
      EXPECT_EQ(reused.sparse, fresh.sparse);
    }
    EXPECT_FALSE(read_accessor(*asset.source, static_cast<int>(model.accessors.size()), "test", reused));
  }
}

// The writer copies an animation verbatim when is_as_read() says it is what the reader made of
// the file's; anything a stage changed must make it false.
TEST(GltfReader, EveryAnimationIsAsReadUntilChanged) {
  for (const char* name : kEveryFixture) {
    SCOPED_TRACE(name);
    Asset asset = load(name);
    ASSERT_NE(asset.source, nullptr);
    for (const Animation& a : asset.scene.animations) {
      EXPECT_TRUE(is_as_read(*asset.source, a)) << a.name;
      EXPECT_EQ(asset.source->animations.at(static_cast<std::size_t>(a.source_index)).shape,
                shape_fingerprint(a));
    }
  }
}

TEST(GltfReader, AGlbReadInPlaceIsAsReadUntilChanged) {
  auto asset = read_gltf(kCorpus / "CMU_01_01" / "CMU_01_01.glb");
  ASSERT_TRUE(asset) << asset.error().message();
  ASSERT_FALSE(asset->scene.animations.empty());
  for (const Animation& a : asset->scene.animations) EXPECT_TRUE(is_as_read(*asset->source, a));
  Animation changed = asset->scene.animations[0];
  changed.samplers.back().values.back() += 1e-3;
  EXPECT_FALSE(is_as_read(*asset->source, changed));
}

TEST(GltfReader, AChangedKeyIsNotAsReadThoughTheShapeIs) {
  Asset asset = load("two_bone_arm.gltf");
  const Animation& read = asset.scene.animations[0];
  Animation changed = read;
  changed.samplers[0].values[1] = std::nextafter(changed.samplers[0].values[1], 2.0);
  EXPECT_FALSE(is_as_read(*asset.source, changed));
  EXPECT_EQ(shape_fingerprint(changed), shape_fingerprint(read));
  changed = read;
  changed.samplers[1].times.set(1, std::nextafter(changed.samplers[1].times[1], 0.0));
  EXPECT_FALSE(is_as_read(*asset.source, changed));
  changed = read;
  changed.samplers[0].times.pop_back();
  changed.samplers[0].values.resize(changed.samplers[0].times.size() * changed.samplers[0].stride());
  EXPECT_NE(shape_fingerprint(changed), shape_fingerprint(read));
  EXPECT_FALSE(is_as_read(*asset.source, changed));
  changed = read;
  changed.name += " (edited)";
  EXPECT_FALSE(is_as_read(*asset.source, changed));
  changed = read;
  changed.source_index = -1;  // a new animation
  EXPECT_FALSE(is_as_read(*asset.source, changed));
  for (double& v : changed.samplers[0].values) v = -v;  // rotations negated: the same, but not as read
  changed.source_index = read.source_index;
  EXPECT_FALSE(is_as_read(*asset.source, changed));
  EXPECT_TRUE(is_as_read(*asset.source, read));
}

// The writer finds samplers with the same key times by this hash: arrays that differ only in
// signs (two flips in the same hash lane, as a plain xor-multiply hash would cancel) must differ.
TEST(HashDoubles, TellsArraysApartThatDifferInSignsOnly) {
  std::vector<double> q(64);
  for (std::size_t i = 0; i < q.size(); ++i) q[i] = 0.01 * static_cast<double>(i + 1);
  const std::uint64_t h = hash_doubles(q);
  for (std::size_t gap : {1u, 2u, 4u, 8u, 16u}) {
    std::vector<double> flipped = q;
    flipped[3] = -flipped[3];
    flipped[3 + gap] = -flipped[3 + gap];
    EXPECT_NE(hash_doubles(flipped), h) << "gap " << gap;
  }
  std::vector<double> all = q;
  for (double& v : all) v = -v;
  EXPECT_NE(hash_doubles(all), h);
  EXPECT_NE(hash_doubles(std::vector<double>{0.0}), hash_doubles(std::vector<double>{-0.0}));
  EXPECT_NE(hash_doubles(std::vector<double>{}), hash_doubles(std::vector<double>{0.0}));
}

}  // namespace
}  // namespace skelpipe::io
