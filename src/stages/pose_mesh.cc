// Stage `pose_mesh` (stages/pose_mesh.h has the contract).
#include "skelpipe/stages/pose_mesh.h"

#include <algorithm>
#include <cstdio>
#include <optional>

#include <glm/geometric.hpp>

#include "skelpipe/io/mesh_reader.h"
#include "skelpipe/io/source_scene.h"
#include "skelpipe/stages/resample.h"
#include "skelpipe/stages/side_files.h"
#include "skelpipe/util/file_template.h"

namespace skelpipe {
namespace {

constexpr std::string_view kKeys[] = {"animation", "time", "format"};

std::string time_text(double t, int digits) {
  char text[48];
  std::snprintf(text, sizeof text, "%.*f", digits, t);
  return text;
}

// The decimals {time} takes for `times` (sorted, distinct): 3 (milliseconds), or as many more as
// keep every two of them apart (a clip above 1 kHz), at most 9.
int time_digits(const std::vector<double>& times) {
  for (int digits = 3; digits < 9; ++digits) {
    bool apart = true;
    for (std::size_t i = 1; apart && i < times.size(); ++i)
      apart = time_text(times[i - 1], digits) != time_text(times[i], digits);
    if (apart) return digits;
  }
  return 9;
}

// One posed mesh file to make: which clip (null: the rest pose) and when.
struct Pose {
  const Animation* clip = nullptr;
  std::size_t animation = 0;
  double time = 0;
  std::filesystem::path path;
};

class PoseMeshStage final : public Stage {
 public:
  explicit PoseMeshStage(PoseMeshOptions options) : options_(std::move(options)) {}

  Status run(Job& job, RunContext& ctx) const override {
    const Scene& scene = job.asset->scene;
    const std::string file = job.input.string();
    auto meshes = io::read_skinned_meshes(*job.asset);
    if (!meshes) return meshes.error();
    if (meshes->empty()) {
      ctx.report.warn("POSE_MESH_NO_SKINNED_MESH", "", "no node has both a mesh and a skin: no mesh file written");
      return Status::ok();
    }
    for (const SkinnedMesh& m : *meshes)
      for (const MeshPrimitive& p : m.primitives)
        if (p.morph_targets > 0)
          ctx.report.warn("POSE_MESH_MORPH_TARGETS_IGNORED",
                          "meshes[" + std::to_string(p.mesh) + "].primitives[" + std::to_string(p.primitive) + "]",
                          std::to_string(p.morph_targets) + " morph targets not applied: the base mesh is posed");
    auto animations = select_animations(scene, options_.animations);
    if (!animations) return animations.error().at(file);

    // Every file is planned (and checked against the run's other files) before any is made.
    SideFiles files = SideFiles::from_job(job, ctx);
    const std::string format(to_string(options_.format));
    std::vector<Pose> poses;
    auto plan = [&](const Animation* clip, std::size_t a, double t, int digits) -> Status {
      const bool rest = clip == nullptr;
      const TemplateValue values[] = {
          {"animation", rest ? std::string("rest") : file_name_part(clip->name, a)},
          {"time", rest ? std::string("rest") : time_text(t, digits)},
          {"format", format}};
      const std::string role = rest ? std::string("posed mesh at rest")
                                    : "posed mesh of animations[" + std::to_string(a) + "] at t=" + time_text(t, 9) + " s";
      auto path = files.plan(options_.output, values, role);
      if (!path) return path.error().at("output");
      poses.push_back({clip, a, t, *path});
      return Status::ok();
    };
    if (options_.rest)
      if (Status s = plan(nullptr, 0, 0, 3); !s) return s.error().at(file);
    for (std::size_t a : *animations) {
      const Animation& clip = scene.animations[a];
      std::vector<double> times = options_.times_s;
      if (options_.every_n_frames > 0) {
        const std::vector<double> keys = io::clip_key_times(*job.asset, clip);
        for (std::size_t k = 0; k < keys.size(); k += static_cast<std::size_t>(options_.every_n_frames))
          times.push_back(keys[k]);
      }
      std::sort(times.begin(), times.end());
      times.erase(std::unique(times.begin(), times.end()), times.end());
      const int digits = time_digits(times);
      for (double t : times)
        if (Status s = plan(&clip, a, t, digits); !s) return s.error().at(file);
    }
    MeshPoser poser(scene, std::move(*meshes), options_.skinning);
    const double held = static_cast<double>(poses.size()) * static_cast<double>(poser.vertex_count()) * 60.0;
    if (held > kMaxPoseMeshBytes)
      return fail(file, ": pose_mesh: ", poses.size(), " files of ", poser.vertex_count(), " vertices would hold about ",
                  held / (1 << 20), " MiB; at most ", kMaxPoseMeshBytes / (1 << 20),
                  " MiB are held for one input (fewer times, or a larger every_n_frames)");
    if (Status s = files.check(ctx.claims); !s) return s.error().at("output").at(file);

    // PLY carries each vertex's distance from where the file as read puts it at that time.
    std::optional<Scene> source;
    if (options_.format == MeshFormat::ply) {
      auto s = io::source_scene(*job.asset);
      if (!s) return s.error();
      source = std::move(*s);
    }
    ClipFrames frames, source_frames;
    std::vector<Vec3> positions, normals, source_positions;
    std::vector<double> error;
    std::size_t duplicated = 0;
    for (std::size_t i = 0; i < poses.size();) {
      // The poses of one clip are sampled in one call.
      std::size_t end = i;
      std::vector<double> times;
      while (end < poses.size() && poses[end].clip == poses[i].clip) times.push_back(poses[end++].time);
      const ClipFrameParts parts{.world_matrices = true, .world_rotations = false};
      sample_clip(scene, poses[i].clip, times, poser.nodes(), frames, parts);
      const Animation* as_read = nullptr;
      if (source && poses[i].clip)
        for (const Animation& a : source->animations)
          if (poses[i].clip->source_index >= 0 && a.source_index == poses[i].clip->source_index) as_read = &a;
      if (as_read) sample_clip(scene, as_read, times, poser.nodes(), source_frames, parts);
      const std::string at = poses[i].clip ? "animations[" + std::to_string(poses[i].animation) + "]." : "rest.";
      std::size_t written = 0;
      for (std::size_t k = i; k < end; ++k) {
        const std::string pose_at =
            poses[k].clip ? "animations[" + std::to_string(poses[k].animation) + "]" : std::string("rest pose");
        if (Status s = poser.pose(frames, k - i, positions, &normals); !s) return s.error().at(pose_at).at(file);
        error.clear();
        if (as_read) {
          if (Status s = poser.pose(source_frames, k - i, source_positions); !s)
            return s.error().at(pose_at + " as read").at(file);
          for (std::size_t v = 0; v < positions.size(); ++v) error.push_back(glm::length(positions[v] - source_positions[v]));
        }
        MeshFileReport made;
        auto bytes = mesh_file_bytes(
            options_.format,
            {.positions = positions, .normals = normals, .vertex_error = error, .triangles = poser.triangles()}, &made);
        if (!bytes) return bytes.error().at(poses[k].path.string()).at(file);
        duplicated = std::max(duplicated, made.vertices_duplicated);
        files.add(poses[k].path, std::move(*bytes));
        ++written;
      }
      ctx.report.figures.push_back({at + "meshes_written", static_cast<double>(written)});
      ctx.report.figures.push_back({at + "vertices", static_cast<double>(poser.vertex_count())});
      ctx.report.figures.push_back({at + "triangles", static_cast<double>(poser.triangles().size() / 3)});
      i = end;
    }
    if (duplicated > 0)
      ctx.report.warn("POSE_MESH_VERTICES_DUPLICATED", "",
                      std::to_string(duplicated) + " vertices written twice: OpenMesh keeps meshes manifold, and " +
                          std::to_string(duplicated / 3) + " triangles meet others along an edge or vertex it cannot share");
    if (Status w = files.write(ctx.report); !w) return w.error().at(file);
    return Status::ok();
  }

 private:
  PoseMeshOptions options_;
};

}  // namespace

Result<PoseMeshOptions> read_pose_mesh_options(OptionReader& in) {
  PoseMeshOptions o;
  std::string format = "obj", skinning = "lbs";
  in.read("times", o.times_s, {.doc = "clip times to pose, in seconds", .unit = "s", .min = 0});
  in.read("every_n_frames", o.every_n_frames,
          {.doc = "also every n-th of the clip's key times, from the first (0: none)", .min = 0});
  in.read("rest", o.rest,
          {.doc = "also the rest pose (the nodes' own transforms, no animation); without times or every_n_frames "
                  "it is the default"});
  in.read("format", format, {.doc = "mesh file format", .choices = {"obj", "ply", "off", "stl"}});
  in.read("output", o.output,
          {.doc = "file template, as the pipeline's `output` plus {animation}, {time} (\"0.500\", or \"rest\") "
                  "and {format}; {output_dir}: the glTF output's folder"});
  in.read("skinning", skinning,
          {.doc = "lbs (linear blend, as glTF defines it) or dqs (dual quaternions, scale and shear apart)",
           .choices = {"lbs", "dqs"}});
  in.read("animations", o.animations, {.doc = "animations to pose, by name or index (default: all)"});
  if (Status s = in.finish(); !s) return s.error();
  o.format = parse_mesh_format(format).value_or(MeshFormat::obj);
  o.skinning = skinning == "dqs" ? SkinningMethod::dqs : SkinningMethod::lbs;
  // Nothing asked for: the rest pose, unless that was turned off too.
  if (o.times_s.empty() && o.every_n_frames == 0 && !o.rest) {
    if (in.given("rest")) return in.error("rest", "nothing to pose: give times, every_n_frames or rest: true");
    o.rest = true;
  }
  if (Status s = check_side_file_template(o.output, kKeys); !s) return in.error("output", s.error().message());
  const std::string ext = "." + format;
  const bool ends = o.output.ends_with(ext) || o.output.ends_with(".{format}");
  if (!ends) return in.error("output", "must end in " + ext + " or .{format} (format: " + format + "), got \"" + o.output + "\"");
  // A batch shares one template: without the input's name every input would write the same files.
  if (!has_placeholder(o.output, "stem") && !has_placeholder(o.output, "name"))
    return in.error("output", "must name the input ({stem} or {name}), so that the inputs of a batch never share a "
                              "mesh file; got \"" + o.output + "\"");
  const bool many_times = o.times_s.size() + (o.every_n_frames > 0 ? 2 : 0) + (o.rest ? 1 : 0) > 1;
  if (many_times && !has_placeholder(o.output, "time"))
    return in.error("output", "makes one file per input, but several poses are asked for: put {time} in it");
  return o;
}

std::unique_ptr<Stage> make_pose_mesh_stage(PoseMeshOptions options) {
  return std::make_unique<PoseMeshStage>(std::move(options));
}

StageInfo pose_mesh_stage_info() {
  return {"pose_mesh",
          "Write the skinned meshes posed at chosen times (OBJ, PLY, OFF or STL, world space). The scene is not "
          "changed.",
          [](OptionReader& in) -> Result<std::unique_ptr<Stage>> {
            auto o = read_pose_mesh_options(in);
            if (!o) return o.error();
            return make_pose_mesh_stage(std::move(*o));
          }};
}

}  // namespace skelpipe
