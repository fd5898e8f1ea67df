// Load + sample of CMU_01_01 (31 joints, 22.9 s at 120 Hz): how fast skelpipe turns a file into
// world-space joint transforms. Reports joint-samples per second (one joint at one time, with its
// local TRS from the channels and its world transform from forward kinematics).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/sample/pose.h"

namespace {

std::string corpus_file(const char* relative) {
  const char* dir = std::getenv("SKELPIPE_CORPUS_DIR");
  return std::string(dir ? dir : SKELPIPE_CORPUS_DIR) + "/" + relative;
}

const char* kClip = "CMU_01_01/CMU_01_01.glb";

// Samples every animation at every key time of the file, as `skelpipe sample --keys` would
// without the midpoints; returns the number of joint-samples.
double sample_all(const skelpipe::Scene& scene) {
  using namespace skelpipe;
  std::size_t joints = 0;
  for (const Skin& s : scene.skins) joints += s.joints.size();
  Pose pose;
  std::vector<Mat4> world;
  double samples = 0;
  for (const Animation& a : scene.animations) {
    PoseSampler sampler(scene, &a);
    for (double t : a.key_times()) {
      sampler.sample(t, pose);
      sampler.world_transforms(pose, world);
      benchmark::DoNotOptimize(world.data());
      samples += static_cast<double>(joints);
    }
  }
  return samples;
}

void BM_Load(benchmark::State& state) {
  const std::string path = corpus_file(kClip);
  for (auto _ : state) {
    auto asset = skelpipe::io::read_gltf(path);
    if (!asset) {
      state.SkipWithError(asset.error().message().c_str());
      return;
    }
    benchmark::DoNotOptimize(asset->scene.animations.data());
  }
}
BENCHMARK(BM_Load)->Unit(benchmark::kMillisecond);

void BM_Sample(benchmark::State& state) {
  auto asset = skelpipe::io::read_gltf(corpus_file(kClip));
  if (!asset) {
    state.SkipWithError(asset.error().message().c_str());
    return;
  }
  double samples = 0;
  for (auto _ : state) samples += sample_all(asset->scene);
  state.counters["joint_samples_per_s"] = benchmark::Counter(samples, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Sample)->Unit(benchmark::kMillisecond);

void BM_LoadAndSample(benchmark::State& state) {
  const std::string path = corpus_file(kClip);
  double samples = 0;
  for (auto _ : state) {
    auto asset = skelpipe::io::read_gltf(path);
    if (!asset) {
      state.SkipWithError(asset.error().message().c_str());
      return;
    }
    samples += sample_all(asset->scene);
  }
  state.counters["joint_samples_per_s"] = benchmark::Counter(samples, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LoadAndSample)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
