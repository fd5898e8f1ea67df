// Issue 12, benchmark 8: the twists of CMU_01_01 (31 joints x 2,752 key times at 120 Hz), as
// joint-frames per second (one joint at one frame), phase by phase: whole-clip sampling with
// world rotations (sample/clip_frames.h), pose_coordinates() (kin/pose_coords.h: rotation
// vectors, offsets, local and spatial twists), both; then the export: the arrays
// (kin/pose_export.h) and their .npz write (io/array_file.h).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "skelpipe/io/array_file.h"
#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/kin/pose_export.h"
#include "skelpipe/sample/pose.h"

namespace {

using namespace skelpipe;

std::string corpus_file(const char* relative) {
  const char* dir = std::getenv("SKELPIPE_CORPUS_DIR");
  return std::string(dir ? dir : SKELPIPE_CORPUS_DIR) + "/" + relative;
}

// The clip, its skeleton, times and one evaluation of each phase, made once.
struct Clip {
  Scene scene;
  Skeleton skeleton;
  std::vector<double> times;
  ClipFrames frames;
  ClipFrameParts parts;  // what pose_coordinates() needs of the clip (pose_coordinate_parts)
  PoseCoordinates coords;
  double height = 0;
  std::string error;
};

const Clip& clip() {
  static const Clip loaded = [] {
    Clip c;
    auto asset = io::read_gltf(corpus_file("CMU_01_01/CMU_01_01.glb"));
    if (!asset) {
      c.error = asset.error().message();
      return c;
    }
    c.scene = std::move(asset->scene);
    auto k = make_skeleton(c.scene, 0);
    if (!k) {
      c.error = k.error().message();
      return c;
    }
    c.skeleton = std::move(*k);
    c.times = c.scene.animations[0].key_times();
    c.height = skeleton_height(c.scene);
    c.parts = pose_coordinate_parts(c.scene, &c.scene.animations[0], c.skeleton);
    sample_clip(c.scene, &c.scene.animations[0], c.times, c.skeleton.nodes, c.frames, c.parts);
    pose_coordinates(c.skeleton, c.frames, PoseReference::world_aligned, c.height, c.coords);
    return c;
  }();
  return loaded;
}

void count(benchmark::State& state, const Clip& c) {
  state.counters["joint_frames_per_s"] = benchmark::Counter(
      static_cast<double>(c.times.size() * c.skeleton.size()), benchmark::Counter::kIsIterationInvariantRate);
}

#define SKIP_ON_ERROR(c)                       \
  if (!(c).error.empty()) {                    \
    state.SkipWithError((c).error.c_str());    \
    return;                                    \
  }

void BM_SampleClip(benchmark::State& state) {
  const Clip& c = clip();
  SKIP_ON_ERROR(c);
  ClipFrames frames;
  for (auto _ : state) {
    sample_clip(c.scene, &c.scene.animations[0], c.times, c.skeleton.nodes, frames, c.parts);
    benchmark::DoNotOptimize(frames.world_rotation.data());
  }
  count(state, c);
}
BENCHMARK(BM_SampleClip)->Unit(benchmark::kMillisecond);

void BM_PoseCoordinates(benchmark::State& state) {
  const Clip& c = clip();
  SKIP_ON_ERROR(c);
  PoseCoordinates coords;
  for (auto _ : state) {
    pose_coordinates(c.skeleton, c.frames, PoseReference::world_aligned, c.height, coords);
    benchmark::DoNotOptimize(coords.spatial_twist.data());
  }
  count(state, c);
}
BENCHMARK(BM_PoseCoordinates)->Unit(benchmark::kMillisecond);

void BM_Twists(benchmark::State& state) {  // what the stage computes per clip
  const Clip& c = clip();
  SKIP_ON_ERROR(c);
  ClipFrames frames;
  PoseCoordinates coords;
  for (auto _ : state) {
    sample_clip(c.scene, &c.scene.animations[0], c.times, c.skeleton.nodes, frames, c.parts);
    pose_coordinates(c.skeleton, frames, PoseReference::world_aligned, c.height, coords);
    benchmark::DoNotOptimize(coords.spatial_twist.data());
  }
  count(state, c);
}
BENCHMARK(BM_Twists)->Unit(benchmark::kMillisecond);

void BM_ExportArrays(benchmark::State& state) {
  const Clip& c = clip();
  SKIP_ON_ERROR(c);
  for (auto _ : state) {
    std::vector<NamedArray> arrays = pose_export_arrays(c.skeleton, c.coords, c.times, UpAxis::z);
    benchmark::DoNotOptimize(arrays.data());
  }
  count(state, c);
}
BENCHMARK(BM_ExportArrays)->Unit(benchmark::kMillisecond);

// Arrays + the .npz written (atomically) into the temporary folder.
void BM_ExportNpz(benchmark::State& state) {
  const Clip& c = clip();
  SKIP_ON_ERROR(c);
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("skelpipe_twists_bench_" + std::to_string(::getpid()) + ".npz");
  for (auto _ : state) {
    std::vector<NamedArray> arrays = pose_export_arrays(c.skeleton, c.coords, c.times, UpAxis::z);
    if (Status s = io::write_array_file(file, arrays); !s) {
      state.SkipWithError(s.error().message().c_str());
      break;
    }
  }
  std::error_code ec;
  state.counters["bytes"] = static_cast<double>(std::filesystem::file_size(file, ec));
  std::filesystem::remove(file, ec);
  count(state, c);
}
BENCHMARK(BM_ExportNpz)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
