// Where the time of `skelpipe resample` / `skelpipe reduce` goes, phase by phase, in one process:
// read (io::read_gltf), resample_clip, reduce_clip, write (io::write_gltf). A plain main with a
// steady clock (not Google Benchmark: each phase runs once per round on real files).
//
//   resample_bench FILE [--fps 30] [--tolerance-m 1e-4] [--rounds 5] [--out DIR] [--plain-malloc]
//
// Prints the median (and minimum) milliseconds of each phase and keys per second. The allocator is
// tuned as the CLI's (cli/main.cc: one heap, never trimmed, on transparent huge pages), so the
// phases show computing rather than page faults of fresh memory; `--plain-malloc` leaves glibc's
// defaults. The whole-process comparison with gltfpack and glTF-Transform is
// bench/resample_peers.py.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/io/gltf_writer.h"
#include "skelpipe/stages/reduce.h"
#include "skelpipe/stages/resample.h"
#include "skelpipe/util/process_memory.h"

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

double minimum(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end());
}


}  // namespace

int main(int argc, char** argv) {
  using namespace skelpipe;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE [--fps N] [--tolerance-m M] [--rounds N] [--out DIR] [--plain-malloc]\n", argv[0]);
    return 2;
  }
  const std::string file = argv[1];
  double fps = 30, tolerance = 1e-4;
  int rounds = 5;
  std::filesystem::path out_dir = std::filesystem::temp_directory_path();
  bool plain_malloc = false;
  for (int i = 2; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--plain-malloc") {
      plain_malloc = true;
      continue;
    }
    if (i + 1 >= argc) break;
    const char* value = argv[++i];
    if (flag == "--fps") fps = std::atof(value);
    else if (flag == "--tolerance-m") tolerance = std::atof(value);
    else if (flag == "--rounds") rounds = std::atoi(value);
    else if (flag == "--out") out_dir = value;
  }
  if (!plain_malloc) tune_memory_for_short_runs();
  std::vector<double> t_read, t_resample, t_write_resampled, t_reduce, t_write_reduced;
  std::size_t keys_in = 0, keys_resampled = 0, keys_reduced = 0;
  for (int r = 0; r < rounds; ++r) {
    auto t0 = Clock::now();
    auto asset = io::read_gltf(file);
    t_read.push_back(ms_since(t0));
    if (!asset) {
      std::fprintf(stderr, "error: %s\n", asset.error().message().c_str());
      return 1;
    }
    io::Asset resampled = *asset;
    io::Asset reduced = *asset;
    ResampleOptions ro;
    ro.fps = fps;
    ReduceOptions rd;
    rd.tolerance_m = tolerance;
    keys_in = keys_resampled = keys_reduced = 0;
    t0 = Clock::now();
    for (Animation& a : resampled.scene.animations) {
      keys_in += count_keys(a).total();
      auto res = resample_clip(resampled.scene, a, ro);
      if (!res) return 1;
      keys_resampled += res->keys_after.total();
      a = std::move(res->animation);
    }
    t_resample.push_back(ms_since(t0));
    t0 = Clock::now();
    if (!io::write_gltf(resampled, out_dir / "resample_bench_resampled.glb")) return 1;
    t_write_resampled.push_back(ms_since(t0));
    t0 = Clock::now();
    for (Animation& a : reduced.scene.animations) {
      auto res = reduce_clip(reduced.scene, a, rd);
      if (!res) return 1;
      keys_reduced += res->keys_after.total();
      a = std::move(res->animation);
    }
    t_reduce.push_back(ms_since(t0));
    t0 = Clock::now();
    if (!io::write_gltf(reduced, out_dir / "resample_bench_reduced.glb")) return 1;
    t_write_reduced.push_back(ms_since(t0));
  }
  std::printf("%s: %zu keys; %d rounds, median (min) ms%s\n", file.c_str(), keys_in, rounds,
              plain_malloc ? ", glibc's default malloc" : "");
  std::printf("  read_gltf                %9.1f (%6.1f) ms\n", median(t_read), minimum(t_read));
  std::printf("  resample_clip (%g fps)   %9.1f (%6.1f) ms  -> %zu keys, %.3g input keys/s\n", fps,
              median(t_resample), minimum(t_resample), keys_resampled,
              static_cast<double>(keys_in) / (median(t_resample) / 1e3));
  std::printf("  write_gltf (resampled)   %9.1f (%6.1f) ms\n", median(t_write_resampled),
              minimum(t_write_resampled));
  std::printf("  reduce_clip (%g m)    %9.1f (%6.1f) ms  -> %zu keys, %.3g input keys/s\n", tolerance,
              median(t_reduce), minimum(t_reduce), keys_reduced,
              static_cast<double>(keys_in) / (median(t_reduce) / 1e3));
  std::printf("  write_gltf (reduced)     %9.1f (%6.1f) ms\n", median(t_write_reduced),
              minimum(t_write_reduced));
  return 0;
}
