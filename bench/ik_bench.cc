// Issue 13, acceptance 5: two-foot locking through apply_ik (stages/ik.h), as frames per second
// (frames of the clip locked per second of CPU time: contact detection, solving and write-back)
// and the solver's mean iterations per solved frame.
//   BM_LockFeet_PAB_Walk  PAB_Walk (66 joints, 41 frames at 30 Hz) made to skate by
//                         tests/tools/skate_clip.py; LeftFoot:LeftUpLeg, RightFoot:RightUpLeg
//                         (three-joint chains).
//   BM_LockFeet_Stress    the stress clip of ../shared/bench/gen_stress.py (100 joints, 60 s at
//                         120 Hz, 7,200 frames); foot_L:upleg_L, foot_R:upleg_R (five-joint chains:
//                         upleg, upleg_twist, leg, leg_twist, foot). Its synthetic feet swing
//                         all the time, so automatic detection finds contacts at few frames.
//   BM_LockFeet_Stress_EveryFrame  the same with the contacts given as frames: back-to-back
//                         6-frame contacts of each foot (the right foot's 3 frames later), so
//                         that both legs are held, and solved together, at every frame (blend
//                         windows, where nothing is solved, have no frame between contacts that
//                         touch): the two-leg problem's cost per frame on the 100-joint rig.
//   BM_LockFeet_Stress_Alternating  6-frame contacts every 12 frames, the feet alternating, so
//                         that at every frame one leg is held (solved) and the other eases in
//                         or out of its contact (blend windows of 0.1 s = 12 frames).
// Each iteration locks a fresh copy of the loaded scene (the copy is not timed).
//
// The inputs are made once into bench-data/ (or $SKELPIPE_BENCH_DATA):
//   /usr/bin/python3 ../shared/bench/gen_stress.py --only stress --out bench-data
//   /usr/bin/python3 tests/tools/skate_clip.py ../shared/corpus/PAB_Walk/PAB_Walk.glb bench-data/PAB_Walk_skated.glb
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>
#include <utility>

#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/stages/ik.h"

namespace {

using namespace skelpipe;

std::string data_file(const char* name) {
  const char* dir = std::getenv("SKELPIPE_BENCH_DATA");
  return std::string(dir ? dir : SKELPIPE_BENCH_DATA_DIR) + "/" + name;
}

struct Input {
  Scene scene;
  IkOptions options;
  std::string error;
};

IkOptions lock_feet(const char* left_foot, const char* left_root, const char* right_foot,
                    const char* right_root) {
  IkOptions o;
  for (auto [foot, root] : {std::pair{left_foot, left_root}, std::pair{right_foot, right_root}}) {
    IkConstraint c;
    c.kind = IkConstraintKind::lock_contacts;
    c.effector = foot;
    c.chain_root = root;
    c.orientation = true;  // the stage's default for lock_contacts
    o.constraints.push_back(c);
  }
  return o;
}

Input load(const std::string& file, IkOptions options) {
  Input in;
  in.options = std::move(options);
  auto asset = io::read_gltf(file);
  if (!asset) {
    in.error = asset.error().message() + " (see bench/ik_bench.cc for how to make it)";
    return in;
  }
  in.scene = std::move(asset->scene);
  return in;
}

void lock(benchmark::State& state, const Input& in) {
  if (!in.error.empty()) {
    state.SkipWithError(in.error.c_str());
    return;
  }
  double frames = 0, solved = 0, iterations = 0;
  for (auto _ : state) {
    state.PauseTiming();
    Scene scene = in.scene;
    state.ResumeTiming();
    auto report = apply_ik(scene, in.options);
    if (!report) {
      state.SkipWithError(report.error().message().c_str());
      return;
    }
    benchmark::DoNotOptimize(scene.animations.data());
    for (const IkAnimationReport& a : report->animations) {
      frames += static_cast<double>(a.frames);
      solved += static_cast<double>(a.frames_solved);
      iterations += a.iterations_mean * static_cast<double>(a.frames_solved);
    }
  }
  state.counters["frames_per_s"] = benchmark::Counter(frames, benchmark::Counter::kIsRate);
  state.counters["solved_frames_per_s"] = benchmark::Counter(solved, benchmark::Counter::kIsRate);
  state.counters["iterations_mean"] = solved > 0 ? iterations / solved : 0.0;
  state.counters["solved_share"] = frames > 0 ? solved / frames : 0.0;
}

void BM_LockFeet_PAB_Walk(benchmark::State& state) {
  static const Input in = load(data_file("PAB_Walk_skated.glb"),
                               lock_feet("LeftFoot", "LeftUpLeg", "RightFoot", "RightUpLeg"));
  lock(state, in);
}
BENCHMARK(BM_LockFeet_PAB_Walk)->Unit(benchmark::kMillisecond);

void BM_LockFeet_Stress(benchmark::State& state) {
  static const Input in =
      load(data_file("stress.glb"), lock_feet("foot_L", "upleg_L", "foot_R", "upleg_R"));
  lock(state, in);
}
BENCHMARK(BM_LockFeet_Stress)->Unit(benchmark::kMillisecond);

// The stress clip with the feet's contacts given as frames: 6-frame contacts starting at
// k `every` for the left foot, `offset` frames later for the right.
Input stress_contacts(std::size_t every, std::size_t offset) {
  Input i = load(data_file("stress.glb"), lock_feet("foot_L", "upleg_L", "foot_R", "upleg_R"));
  if (!i.error.empty()) return i;
  const std::size_t frames = i.scene.animations.at(0).key_times().size();
  for (std::size_t c = 0; c < 2; ++c)
    for (std::size_t f = offset * c; f + 5 < frames; f += every)
      i.options.constraints[c].contact_frames.push_back({double(f), double(f + 5)});
  return i;
}

void BM_LockFeet_Stress_EveryFrame(benchmark::State& state) {
  static const Input in = stress_contacts(6, 3);
  lock(state, in);
}
BENCHMARK(BM_LockFeet_Stress_EveryFrame)->Unit(benchmark::kMillisecond);

void BM_LockFeet_Stress_Alternating(benchmark::State& state) {
  static const Input in = stress_contacts(12, 6);
  lock(state, in);
}
BENCHMARK(BM_LockFeet_Stress_Alternating)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
