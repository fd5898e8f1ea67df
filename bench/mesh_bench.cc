// Issue 14, acceptance 5: the mesh side's per-frame costs and the report stage per input.
//   BM_SkinLbs/DQS       mesh/skinning.h on the largest corpus mesh (PAB_Arnaud_Atlas: 3,748
//                        vertices, one primitive, 53 joints, one influence set), one frame: the
//                        joint matrices are made once, each iteration skins every vertex
//                        (positions, or positions and normals). DQS includes prepare_dqs() of the
//                        frame's matrices (a per-frame cost). Counter vertices_per_s.
//   BM_MeshPoserPose     MeshPoser::pose of one sampled frame of that asset (joint matrices from
//                        the frame, then LBS): what the report and pose_mesh pay per frame.
//   BM_VertexError       measure_vertex_error (mesh/vertex_error.h) of a reduced clip against the
//                        one as read (reduce at 1e-4 m), at the stages' times (error_times():
//                        keys of both and midpoints), sampling included; counter frames_per_s.
//                        PAB_Arnaud_Atlas (901 times x 3,748 vertices) and CMU_01_01 (5,503 x
//                        1,116).
//   BM_ReportStage       make_report_stage() run on a Job whose clip was reduced at 1e-4 m (not
//                        timed), the page and contact sheet written to a temporary folder: the
//                        report stage's time per input, CMU_01_01 and PAB_Walk.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/io/mesh_reader.h"
#include "skelpipe/mesh/posed_mesh.h"
#include "skelpipe/mesh/skinning.h"
#include "skelpipe/mesh/vertex_error.h"
#include "skelpipe/sample/clip_frames.h"
#include "skelpipe/sample/error_metric.h"
#include "skelpipe/stages/reduce.h"
#include "skelpipe/stages/report.h"

namespace {

using namespace skelpipe;

std::string corpus_file(const char* asset, const char* file) {
  return std::string(SKELPIPE_CORPUS_DIR) + "/" + asset + "/" + file;
}

// An asset as read, its skinned meshes, and its first animation reduced at 1e-4 m.
struct Input {
  std::optional<io::Asset> asset;
  std::vector<SkinnedMesh> meshes;
  Animation reduced;
  std::string error;
};

Input load(const std::string& file) {
  Input in;
  auto asset = io::read_gltf(file);
  if (!asset) {
    in.error = asset.error().message();
    return in;
  }
  auto meshes = io::read_skinned_meshes(*asset);
  if (!meshes || meshes->empty()) {
    in.error = meshes ? file + ": no skinned mesh" : meshes.error().message();
    return in;
  }
  in.meshes = std::move(*meshes);
  auto r = reduce_clip(asset->scene, asset->scene.animations.at(0), ReduceOptions{});
  if (!r) {
    in.error = r.error().message();
    return in;
  }
  in.reduced = std::move(r->animation);
  in.asset = std::move(*asset);
  return in;
}

const Input& atlas() {
  static const Input in = load(corpus_file("PAB_Arnaud_Atlas", "PAB_Arnaud_Atlas.glb"));
  return in;
}
const Input& cmu() {
  static const Input in = load(corpus_file("CMU_01_01", "CMU_01_01.glb"));
  return in;
}
const Input& pab_walk() {
  static const Input in = load(corpus_file("PAB_Walk", "PAB_Walk.glb"));
  return in;
}

// The joint matrices of the first mesh's skin at the middle of the first animation.
std::vector<Mat4> joint_matrices_mid_clip(const Input& in) {
  const Scene& scene = in.asset->scene;
  const Animation& a = scene.animations.at(0);
  const Skin& skin = scene.skins.at(static_cast<std::size_t>(in.meshes[0].skin));
  ClipFrames frames;
  const std::vector<double> t = {0.5 * a.duration()};
  sample_clip(scene, &a, t, skin.joints, frames, {.world_matrices = true, .world_rotations = false});
  std::vector<Mat4> model_T_joint(skin.joints.size()), out(skin.joints.size());
  for (std::size_t j = 0; j < skin.joints.size(); ++j) model_T_joint[j] = frames.model_T_node[frames.at(0, j)];
  joint_matrices(model_T_joint, skin.inverse_bind_matrices, out);
  return out;
}

enum class Method { lbs, dqs };

void skin(benchmark::State& state, Method method, bool with_normals) {
  const Input& in = atlas();
  if (!in.error.empty()) {
    state.SkipWithError(in.error.c_str());
    return;
  }
  const MeshPrimitive& p = in.meshes[0].primitives[0];
  if (with_normals && p.normals.empty()) {
    state.SkipWithError("the primitive has no NORMAL");
    return;
  }
  const std::vector<Mat4> matrices = joint_matrices_mid_clip(in);
  std::vector<Vec3> positions(p.vertex_count()), normals(with_normals ? p.vertex_count() : 0);
  std::vector<DqsJoint> dqs;
  const SkinningJob job{.matrices = matrices,
                        .positions = p.positions,
                        .normals = with_normals ? std::span<const Vec3>(p.normals) : std::span<const Vec3>(),
                        .sets = p.influences.sets,
                        .joints = p.influences.joints,
                        .weights = p.influences.weights,
                        .out_positions = positions,
                        .out_normals = normals};
  for (auto _ : state) {
    if (method == Method::lbs) {
      skin_lbs(job);
    } else {
      if (prepare_dqs(matrices, dqs)) {
        state.SkipWithError("a joint matrix DQS cannot represent");
        return;
      }
      skin_dqs(job, dqs);
    }
    benchmark::DoNotOptimize(positions.data());
    benchmark::ClobberMemory();
  }
  state.counters["vertices"] = static_cast<double>(p.vertex_count());
  state.counters["vertices_per_s"] =
      benchmark::Counter(static_cast<double>(p.vertex_count()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_SkinLbs(benchmark::State& state) { skin(state, Method::lbs, false); }
void BM_SkinLbsNormals(benchmark::State& state) { skin(state, Method::lbs, true); }
void BM_SkinDqs(benchmark::State& state) { skin(state, Method::dqs, false); }
void BM_SkinDqsNormals(benchmark::State& state) { skin(state, Method::dqs, true); }

void BM_MeshPoserPose(benchmark::State& state) {
  const Input& in = atlas();
  if (!in.error.empty()) {
    state.SkipWithError(in.error.c_str());
    return;
  }
  const Scene& scene = in.asset->scene;
  MeshPoser poser(scene, in.meshes, SkinningMethod::lbs);
  const Animation& a = scene.animations.at(0);
  ClipFrames frames;
  const std::vector<double> t = {0.5 * a.duration()};
  sample_clip(scene, &a, t, poser.nodes(), frames, {.world_matrices = true, .world_rotations = false});
  std::vector<Vec3> positions;
  for (auto _ : state) {
    if (Status s = poser.pose(frames, 0, positions); !s) {
      state.SkipWithError(s.error().message().c_str());
      return;
    }
    benchmark::DoNotOptimize(positions.data());
  }
  state.counters["vertices_per_s"] =
      benchmark::Counter(static_cast<double>(poser.vertex_count()), benchmark::Counter::kIsIterationInvariantRate);
}

void vertex_error(benchmark::State& state, const Input& in) {
  if (!in.error.empty()) {
    state.SkipWithError(in.error.c_str());
    return;
  }
  const Scene& scene = in.asset->scene;
  const Animation& original = scene.animations.at(0);
  MeshPoser poser(scene, in.meshes, SkinningMethod::lbs);
  const std::vector<double> keys = in.reduced.key_times();
  const std::vector<double> times = error_times(original, keys);
  double max_m = 0;
  for (auto _ : state) {
    auto e = measure_vertex_error(poser, &original, &in.reduced, times);
    if (!e) {
      state.SkipWithError(e.error().message().c_str());
      return;
    }
    max_m = e->max_m;
  }
  state.counters["times"] = static_cast<double>(times.size());
  state.counters["vertices"] = static_cast<double>(poser.vertex_count());
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(times.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["max_m"] = max_m;
}

void BM_VertexError_PAB_Arnaud_Atlas(benchmark::State& state) { vertex_error(state, atlas()); }
void BM_VertexError_CMU_01_01(benchmark::State& state) { vertex_error(state, cmu()); }

void report_stage(benchmark::State& state, const Input& in, const char* input_file) {
  if (!in.error.empty()) {
    state.SkipWithError(in.error.c_str());
    return;
  }
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "skelpipe_mesh_bench";
  std::filesystem::create_directories(dir);
  Job job{input_file, {}, *in.asset, {}, {}};
  job.asset->scene.animations.at(0) = in.reduced;
  ReportOptions options;
  options.output = (dir / "{stem}.html").string();
  const std::unique_ptr<Stage> stage = make_report_stage(options);
  for (auto _ : state) {
    StageReport report;
    RunContext ctx{report, dir};
    if (Status s = stage->run(job, ctx); !s) {
      state.SkipWithError(s.error().message().c_str());
      return;
    }
  }
  state.counters["inputs_per_s"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_ReportStage_CMU_01_01(benchmark::State& state) {
  report_stage(state, cmu(), SKELPIPE_CORPUS_DIR "/CMU_01_01/CMU_01_01.glb");
}
void BM_ReportStage_PAB_Walk(benchmark::State& state) {
  report_stage(state, pab_walk(), SKELPIPE_CORPUS_DIR "/PAB_Walk/PAB_Walk.glb");
}

BENCHMARK(BM_SkinLbs);
BENCHMARK(BM_SkinLbsNormals);
BENCHMARK(BM_SkinDqs);
BENCHMARK(BM_SkinDqsNormals);
BENCHMARK(BM_MeshPoserPose);
BENCHMARK(BM_VertexError_PAB_Arnaud_Atlas)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VertexError_CMU_01_01)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReportStage_CMU_01_01)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReportStage_PAB_Walk)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
