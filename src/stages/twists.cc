// Stage `twists`: coordinates, figures and exports of a skeleton's poses.
#include "skelpipe/stages/twists.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>

#include "skelpipe/io/array_file.h"
#include "skelpipe/io/asset_files.h"
#include "skelpipe/io/atomic_file.h"
#include "skelpipe/model/hierarchy.h"
#include "skelpipe/sample/pose.h"
#include "skelpipe/stages/resample.h"
#include "skelpipe/stages/side_files.h"
#include "skelpipe/util/file_template.h"

namespace skelpipe {
namespace {

constexpr double kDegPerRad = 180 / std::numbers::pi;

std::string quoted_list(std::size_t count, auto&& name_of) {
  std::string list;
  for (std::size_t i = 0; i < count; ++i) list += (i ? ", " : "") + std::to_string(i) + " \"" + name_of(i) + "\"";
  return list;
}

std::string joint_where(const Scene& scene, const Skeleton& k, std::size_t j) {
  const NodeId n = k.nodes[j];
  return "skins[" + std::to_string(k.skin) + "] joint " + std::to_string(j) + " (nodes[" +
         std::to_string(n.value) + "] \"" + scene.node(n).name + "\")";
}

}  // namespace

Result<std::vector<int>> select_skins(const Scene& scene, std::span<const std::string> selectors) {
  if (scene.skins.empty()) return fail("skin: the file has no skin (nothing to take twists of)");
  std::vector<int> out;
  if (selectors.empty()) {
    for (std::size_t s = 0; s < scene.skins.size(); ++s) out.push_back(static_cast<int>(s));
    return out;
  }
  for (const std::string& sel : selectors) {
    bool found = false;
    for (std::size_t s = 0; s < scene.skins.size(); ++s)
      if (scene.skins[s].name == sel) out.push_back(static_cast<int>(s)), found = true;
    std::size_t index = 0;
    auto r = std::from_chars(sel.data(), sel.data() + sel.size(), index);
    if (!found && r.ec == std::errc() && r.ptr == sel.data() + sel.size() && index < scene.skins.size())
      out.push_back(static_cast<int>(index)), found = true;
    if (!found)
      return fail("skin: no skin \"", sel, "\" (by name or index); the file has ",
                  quoted_list(scene.skins.size(), [&](std::size_t s) { return scene.skins[s].name; }));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

Result<std::vector<double>> twists_times(const Scene& scene, const Animation& a, const Skeleton& k, double fps) {
  if (fps > 0) {
    // resample's grid (float32 times, bounded count), without its off-grid end: an exported
    // file's frames are uniform, so that mocap_framerate is fps.
    ResampleOptions grid;
    grid.fps = fps;
    auto times = resample_times(a, grid);
    if (times && times->size() >= 2 &&
        (*times)[times->size() - 1] - (*times)[times->size() - 2] < (1 - kUniformStepTolerance) / fps)
      times->pop_back();
    return times;
  }
  std::vector<char> moves(a.samplers.size(), 0);
  for (const Channel& c : a.channels) {
    if (c.path == Path::weights || c.sampler < 0 || static_cast<std::size_t>(c.sampler) >= a.samplers.size()) continue;
    for (NodeId j : k.nodes)
      if (is_ancestor_or_self(scene, c.node, j)) {
        moves[static_cast<std::size_t>(c.sampler)] = 1;
        break;
      }
  }
  std::vector<double> times;
  for (std::size_t s = 0; s < a.samplers.size(); ++s)
    if (moves[s]) times.insert(times.end(), a.samplers[s].times.begin(), a.samplers[s].times.end());
  if (times.empty()) times = a.key_times();
  // Keys only on channels skelpipe passes through (KHR_animation_pointer), or none: the clip holds
  // the joints still, and glTF plays it from 0 s, so its one pose is the one at 0 s.
  if (times.empty()) times.push_back(0.0);
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  return times;
}

std::vector<JointMotion> joint_motion(const Animation& a, const Skeleton& k, const PoseCoordinates& c,
                                      std::span<const double> times, double max_step_deg) {
  std::vector<JointMotion> out(k.size());
  for (std::size_t j = 0; j < k.size(); ++j) {
    JointMotion& m = out[j];
    So3 previous;
    for (std::size_t t = 0; t < c.frames; ++t) {
      const std::size_t e = c.at(t, j);
      const double angle = glm::length(c.rotvec[e]) * kDegPerRad;
      m.angle_min_deg = t == 0 ? angle : std::min(m.angle_min_deg, angle);
      m.angle_max_deg = t == 0 ? angle : std::max(m.angle_max_deg, angle);
      const So3 local = So3::exp(c.local_twist[e].w);  // R_j: the same step angle in every reference
      if (t > 0) {
        const double step = (previous.inverse() * local).angle() * kDegPerRad;
        const double dt = times[t] - times[t - 1];
        if (dt > 0) m.max_speed_deg_s = std::max(m.max_speed_deg_s, step / dt);
        if (step > max_step_deg) ++m.steps_over_max_step;
      }
      previous = local;
    }
  }
  // Hemisphere flips of the source keys: the joint's (first) rotation channel.
  for (std::size_t j = 0; j < k.size(); ++j)
    for (const Channel& ch : a.channels) {
      if (ch.node != k.nodes[j] || ch.path != Path::rotation) continue;
      if (ch.sampler < 0 || static_cast<std::size_t>(ch.sampler) >= a.samplers.size()) break;
      const Sampler& s = a.samplers[static_cast<std::size_t>(ch.sampler)];
      if (s.components != 4) break;
      for (std::size_t key = 1; key < s.key_count(); ++key) {
        const std::span<const double> p = s.value(key - 1), q = s.value(key);
        if (p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3] < 0) ++out[j].hemisphere_flips;
      }
      break;
    }
  return out;
}

Status check_twists_template(std::string_view tpl) {
  auto ends_with = [tpl](std::string_view end) {
    return tpl.size() >= end.size() && tpl.substr(tpl.size() - end.size()) == end;
  };
  if (!ends_with(".npz") && !ends_with(".json"))
    return fail("must end in .npz or .json, got \"", tpl, "\"");
  constexpr std::string_view kKeys[] = {"animation", "skin"};
  return check_side_file_template(tpl, kKeys);
}

Result<std::vector<TwistsExport>> plan_twists_exports(std::string_view tpl, const Scene& scene,
                                                      std::span<const std::size_t> animations,
                                                      std::span<const int> skins, SideFiles& files) {
  if (Status s = check_twists_template(tpl); !s) return s.error().at("export");
  if (animations.size() > 1 && !has_placeholder(tpl, "animation"))
    return fail("export: \"", tpl, "\" makes one file, but ", animations.size(), " animations are selected (",
                quoted_list(animations.size(), [&](std::size_t i) { return scene.animations[animations[i]].name; }),
                "): put {animation} in the name, or select one animation");
  if (skins.size() > 1 && !has_placeholder(tpl, "skin"))
    return fail("export: \"", tpl, "\" makes one file, but ", skins.size(), " skins are selected (",
                quoted_list(skins.size(), [&](std::size_t i) { return scene.skins[static_cast<std::size_t>(skins[i])].name; }),
                "): put {skin} in the name, or select one skin");
  std::vector<TwistsExport> out;
  for (std::size_t a : animations)
    for (int s : skins) {
      const TemplateValue values[] = {
          {"animation", file_name_part(scene.animations[a].name, a)},
          {"skin", file_name_part(scene.skins[static_cast<std::size_t>(s)].name, static_cast<std::size_t>(s))}};
      auto file = files.plan(tpl, values, "twists export of animations[" + std::to_string(a) + "] skins[" +
                                              std::to_string(s) + "]");
      if (!file) return file.error().at("export");
      out.push_back({a, s, *file});
    }
  return out;
}

Result<std::vector<TwistsExport>> plan_twists_exports(
    std::string_view tpl, const Scene& scene, std::span<const std::size_t> animations, std::span<const int> skins,
    const std::filesystem::path& input, const std::filesystem::path& input_base,
    const std::filesystem::path& base_dir, std::span<const NamedFile> reads, std::span<const NamedFile> writes) {
  SideFiles files(input, input_base, base_dir, {reads.begin(), reads.end()}, {writes.begin(), writes.end()});
  auto out = plan_twists_exports(tpl, scene, animations, skins, files);
  if (!out) return out;
  if (Status s = files.check(nullptr); !s) return s.error().at("export");
  return out;
}

namespace {

class TwistsStage final : public Stage {
 public:
  explicit TwistsStage(TwistsOptions options) : options_(std::move(options)) {}

  Status run(Job& job, RunContext& ctx) const override {
    if (!job.asset) return fail("twists: no scene loaded (the pipeline must start with load)");
    const Scene& scene = job.asset->scene;
    const std::string file = job.input.string();
    auto skins = select_skins(scene, options_.skins);
    if (!skins) return skins.error().at(file);
    auto animations = select_animations(scene, options_.animations);
    if (!animations) return animations.error().at(file);
    std::vector<TwistsExport> exports;
    SideFiles files = SideFiles::from_job(job, ctx);
    if (!options_.export_template.empty()) {
      auto planned = plan_twists_exports(options_.export_template, scene, *animations, *skins, files);
      if (!planned) return planned.error().at(file);
      exports = std::move(*planned);
      // The other jobs of the run: their inputs, outputs, exports; the report.
      if (Status c = files.check(ctx.claims); !c) return c.error().at("export").at(file);
    }
    const double height = skeleton_height(scene);
    ClipFrames frames;  // reused clip to clip
    PoseCoordinates coords;
    for (int s : *skins) {
      auto full = make_skeleton(scene, s);
      if (!full) return full.error().at(file);
      auto k = select_joints(*full, options_.joints);
      if (!k) return k.error().at(file);
      for (std::size_t a : *animations) {
        const Animation& clip = scene.animations[a];
        const std::string where = file + ": animations[" + std::to_string(a) + "] \"" + clip.name + "\"";
        auto times = twists_times(scene, clip, *k, options_.fps);
        if (!times) return times.error().at(where);
        const double joint_frames = static_cast<double>(times->size()) * static_cast<double>(k->size());
        if (joint_frames > kMaxTwistsJointFrames)
          return fail(where, ": ", times->size(), " frames x ", k->size(), " joints would make ", joint_frames,
                      " joint-frames; at most ", kMaxTwistsJointFrames, " are allowed (a lower fps?)");
        sample_clip(scene, &clip, *times, k->nodes, frames, pose_coordinate_parts(scene, &clip, *k));
        pose_coordinates(*k, frames, options_.reference, height, coords);
        std::string at = "animations[" + std::to_string(a) + "].";
        if (skins->size() > 1) at += "skins[" + std::to_string(s) + "].";
        report(scene, clip, *k, coords, *times, at, "animations[" + std::to_string(a) + "]", ctx.report);
        for (const TwistsExport& e : exports) {
          if (e.animation != a || e.skin != s) continue;
          const std::vector<NamedArray> arrays = pose_export_arrays(*k, coords, *times, options_.up);
          auto bytes = io::array_file_bytes(e.path, arrays);
          if (!bytes) return bytes.error().at(where);
          files.add(e.path, std::move(*bytes));
          ctx.report.figures.push_back({at + "exported", 1, "", e.path.string()});
        }
      }
    }
    // Every clip is checked before anything is written, and the stage's files are one unit: a
    // failed stage leaves none of them.
    if (Status w = files.write(ctx.report); !w) return w.error().at(file);
    return Status::ok();
  }

 private:
  // The figures and warnings of the header for one clip of one skeleton.
  void report(const Scene& scene, const Animation& clip, const Skeleton& k, const PoseCoordinates& c,
              std::span<const double> times, const std::string& at, const std::string& path,
              StageReport& out) const {
    const std::vector<JointMotion> motion = joint_motion(clip, k, c, times, options_.max_step_deg);
    out.figures.push_back({at + "frames", static_cast<double>(c.frames)});
    out.figures.push_back({at + "joints", static_cast<double>(c.joints)});
    std::size_t widest = 0, fastest = 0, flips = 0, steps = 0;
    for (std::size_t j = 0; j < motion.size(); ++j) {
      const JointMotion& m = motion[j];
      if (m.angle_range_deg() > motion[widest].angle_range_deg()) widest = j;
      if (m.max_speed_deg_s > motion[fastest].max_speed_deg_s) fastest = j;
      flips += m.hemisphere_flips;
      steps += m.steps_over_max_step;
    }
    if (!motion.empty()) {
      out.figures.push_back({at + "max_angle_range_deg", motion[widest].angle_range_deg(), "deg",
                             export_joint_name(k, widest)});
      out.figures.push_back({at + "max_speed_deg_s", motion[fastest].max_speed_deg_s, "deg/s",
                             export_joint_name(k, fastest)});
    }
    out.figures.push_back({at + "hemisphere_flips", static_cast<double>(flips)});
    out.figures.push_back({at + "steps_over_max_step", static_cast<double>(steps)});
    for (std::size_t j = 0; j < motion.size(); ++j) {
      const std::string jt = at + "joints[" + std::to_string(j) + "].";
      const std::string name = export_joint_name(k, j);
      out.figures.push_back({jt + "angle_range_deg", motion[j].angle_range_deg(), "deg", name});
      out.figures.push_back({jt + "max_speed_deg_s", motion[j].max_speed_deg_s, "deg/s", name});
      out.figures.push_back({jt + "hemisphere_flips", static_cast<double>(motion[j].hemisphere_flips), "", name});
      out.figures.push_back({jt + "steps_over_max_step", static_cast<double>(motion[j].steps_over_max_step), "", name});
    }
    for (int j : c.translated)
      out.warn("TWISTS_TRANSLATED_JOINT", path,
               "\"" + clip.name + "\": " + joint_where(scene, k, static_cast<std::size_t>(j)) +
                   ": its offset from its parent joint is animated; the twists carry it in "
                   "`offsets` and as a prismatic part of its spatial twist, not in `poses`");
    for (int j : c.scaled)
      out.warn("TWISTS_SCALED_JOINT", path,
               "\"" + clip.name + "\": " + joint_where(scene, k, static_cast<std::size_t>(j)) +
                   ": scaled (its own scale or a node's above it leaves its rest value); scale is "
                   "not a rigid motion and is left out of the twists");
  }

  TwistsOptions options_;
};

}  // namespace

Result<TwistsOptions> read_twists_options(OptionReader& in) {
  TwistsOptions o;
  std::string reference(to_string(o.reference)), up(to_string(o.up));
  in.read("skin", o.skins, {.doc = "skins to take, by name or index (default: every skin)"});
  in.read("joints", o.joints,
          {.doc = "joints to take, by name or index into skin.joints (default: all); each "
                  "hangs from its nearest taken ancestor"});
  in.read("animations", o.animations, {.doc = "animations to take, by name or index (default: all)"});
  in.read("fps", o.fps,
          {.doc = "frame rate: frames at i / fps up to the clip's last key (uniform: "
                  "mocap_framerate = fps); 0: the key times of the channels that move the joints",
           .unit = "Hz", .min = 0, .max = 10000});
  in.read("reference", reference,
          {.doc = "zero pose of the rotation vectors: identity (SMPL's local rotations), rest "
                  "(relative to the rest pose), world_aligned (SMPL's axes on any rig)",
           .choices = {"identity", "rest", "world_aligned"}});
  in.read("up", up,
          {.doc = "the file's up axis: y (glTF's), or z (AMASS: the root turned by +90 deg about X)",
           .choices = {"y", "z"}});
  in.read("max_step_deg", o.max_step_deg,
          {.doc = "a frame-to-frame turn of a joint above this is counted (steps_over_max_step)",
           .unit = "deg", .min = 0, .max = 180, .min_exclusive = true});  // no turn is larger
  in.read("export", o.export_template,
          {.doc = "file template (.npz or .json), as `output` plus {animation}, {skin} and {output_dir} (the glTF output's folder); "
                  "empty: figures only"});
  if (Status s = in.finish(); !s) return s.error();
  if (!o.export_template.empty())
    if (Status s = check_twists_template(o.export_template); !s)
      return in.error("export", s.error().message());
  o.reference = parse_pose_reference(reference).value_or(PoseReference::world_aligned);
  o.up = parse_up_axis(up).value_or(UpAxis::y);
  return o;
}

std::unique_ptr<Stage> make_twists_stage(TwistsOptions options) {
  return std::make_unique<TwistsStage>(std::move(options));
}

StageInfo twists_stage_info() {
  return {"twists",
          "Poses as exponential coordinates and twists (SMPL / AMASS layout): motion figures per "
          "joint, and with `export` one .npz / .json file per animation. The scene is not changed.",
          [](OptionReader& in) -> Result<std::unique_ptr<Stage>> {
            auto o = read_twists_options(in);
            if (!o) return o.error();
            // A pipeline runs over a batch: a name without the input's file name would be the
            // same for every input ({dir} alone is "." for all inputs of one folder). What still
            // clashes (equal stems in two folders) is refused at run time by the run's claims.
            const std::string& tpl = o->export_template;
            if (!tpl.empty() && !has_placeholder(tpl, "stem") && !has_placeholder(tpl, "name"))
              return in.error("export", "must name the input ({stem} or {name}), so that the inputs of "
                                        "a batch never share an export file; got \"" + tpl + "\"");
            return make_twists_stage(std::move(*o));
          }};
}

}  // namespace skelpipe
