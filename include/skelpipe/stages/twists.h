// Stage `twists`: a skeleton's poses as exponential coordinates and twists (kin/pose_coords.h),
// their motion figures, and optionally their export as .npz / .json files (kin/pose_export.h has
// the keys and conventions; io/array_file.h the formats). The stage does not change the scene.
//
// For each selected skin (`skin`, default every skin), animation (`animations`, default all) and
// joint (`joints`, default all; kin/pose_export.h select_joints()):
//   times     `fps` > 0: 0, 1/fps, ... up to the clip's last key, as float32 (resample_times(),
//             stages/resample.h, without the clip's end when it is off the grid: the frames are
//             uniform, so mocap_framerate is fps); `fps` 0 (the default): the key times of every channel that
//             moves a selected joint (its own, or a node's above it), the clip's own key times
//             when none does, and one frame at 0 s when the clip has no key skelpipe models (only
//             KHR_animation_pointer channels, or none).
//   figures   per joint (JointMotion): the range of its rotation angle |r| in `reference`
//             (degrees; the coordinates are continuous, so |r| may pass 180), its largest angular
//             speed (deg/s: the angle of the local rotation's step over the step's time), how many
//             keys of its source rotation channel change hemisphere (dot(q_k, q_k-1) < 0: a sign
//             flip the coordinates never show), and how many steps turn it by more than
//             `max_step_deg` (a jump in the data, or an `fps` too low for the motion).
//   export    one file per (animation, skin): `export` is a template as `output` is (pipeline/
//             inputs.h: {stem}, {name}, {ext}, {dir}) plus {animation} (the animation's name with
//             every character outside [A-Za-z0-9._-] made '_', or its index when that leaves
//             nothing) and {skin} (the skin's name so sanitised, or its index). It must end in
//             .npz or .json; in a pipeline it must hold {stem}, {name} or {dir} (the runner plans
//             outputs, not exports: two inputs of a batch must not share a file; two inputs of
//             the same stem in different folders still need {dir}). {animation} is needed when
//             more than one animation is selected,
//             {skin} when more than one skin is. Relative paths resolve against the pipeline
//             file's folder, as `output` does. An export may not replace a file the run reads
//             (the input, its buffers, images), the job's glTF output, or another export.
//             Each file is written atomically when its clip is done (a later stage's failure
//             does not take it back).
//
// Report figures (StageReport), with P = "animations[i]." ("animations[i].skins[s]." when
// several skins are selected):
//   P frames, P joints,
//   P max_angle_range_deg, P max_speed_deg_s (labelled with their joint's name),
//   P hemisphere_flips, P steps_over_max_step (sums over the joints),
//   P exported (1, labelled with the file written; only with `export`),
//   P joints[j].angle_range_deg / .max_speed_deg_s / .hemisphere_flips / .steps_over_max_step
//     (labelled with the joint's name): the whole table, in the run's JSON report (`run
//     --report`); `skelpipe run` prints no figures, `skelpipe twists export` prints the maxima.
//   Warnings name each joint of `translated` (an animated offset from its parent joint: carried in
//   `offsets` and as a prismatic part of its spatial twist, never in `poses`) and `scaled` (scale
//   is not a rigid motion: left out of the twists), by skin, joint and glTF node.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/kin/pose_coords.h"
#include "skelpipe/kin/pose_export.h"
#include "skelpipe/kin/skeleton.h"
#include "skelpipe/model/scene.h"
#include "skelpipe/stages/side_files.h"
#include "skelpipe/stages/stage.h"
#include "skelpipe/util/file_identity.h"

namespace skelpipe {

struct TwistsOptions {
  std::vector<std::string> skins;       // names or indices; empty: every skin
  std::vector<std::string> joints;      // names or indices into skin.joints; empty: all
  std::vector<std::string> animations;  // names or indices; empty: all
  double fps = 0;                       // Hz; 0: the clip's key times
  PoseReference reference = PoseReference::world_aligned;  // SMPL / AMASS exchange
  UpAxis up = UpAxis::y;
  double max_step_deg = 45;             // a step above it is counted
  std::string export_template;          // empty: no file
};

// Most frames x joints one clip may make (the arrays are about 250 bytes per joint-frame).
inline constexpr double kMaxTwistsJointFrames = 1e8;

// The skins `selectors` name (by name or index), all when empty; sorted, no duplicates. An
// unmatched selector is an error listing the file's skins; a file without skins is an error.
Result<std::vector<int>> select_skins(const Scene& scene, std::span<const std::string> selectors);

// The frame times of the header for `animation` and the joints of `skeleton`.
Result<std::vector<double>> twists_times(const Scene& scene, const Animation& animation,
                                         const Skeleton& skeleton, double fps);

struct JointMotion {
  double angle_min_deg = 0, angle_max_deg = 0;
  double max_speed_deg_s = 0;
  std::size_t hemisphere_flips = 0;
  std::size_t steps_over_max_step = 0;
  double angle_range_deg() const { return angle_max_deg - angle_min_deg; }
};

// The figures of the header, per joint of `skeleton`, from coordinates of `animation` sampled at
// `times` (coords.frames == times.size()).
std::vector<JointMotion> joint_motion(const Animation& animation, const Skeleton& skeleton,
                                      const PoseCoordinates& coords, std::span<const double> times,
                                      double max_step_deg);

// One export file: which animation and skin it holds, where it goes.
struct TwistsExport {
  std::size_t animation = 0;
  int skin = -1;
  std::filesystem::path path;
};

// The export files of a job: the template filled for every (animation, skin), relative paths
// against `base_dir`. `input_base` is what {dir} is relative to (the input's own folder when
// empty). Errors: {animation} missing with several animations selected (listing them), {skin}
// missing with several skins (listing them), an export that would replace a file of `reads`
// (io::asset_files of the input) or of `writes` (the job's glTF output files), or another export.
Result<std::vector<TwistsExport>> plan_twists_exports(
    std::string_view export_template, const Scene& scene, std::span<const std::size_t> animations,
    std::span<const int> skins, const std::filesystem::path& input, const std::filesystem::path& input_base,
    const std::filesystem::path& base_dir, std::span<const NamedFile> reads, std::span<const NamedFile> writes);

// The same, planned into `files` (stages/side_files.h): checked and claimed with the job's other
// side files.
Result<std::vector<TwistsExport>> plan_twists_exports(std::string_view export_template, const Scene& scene,
                                                      std::span<const std::size_t> animations,
                                                      std::span<const int> skins, SideFiles& files);

// Checks a template before any file is read: known placeholders, .npz or .json.
Status check_twists_template(std::string_view export_template);

// The stage's options, each declared once (`skelpipe stages twists`); the verb reads its flags
// through the same declarations.
Result<TwistsOptions> read_twists_options(OptionReader& in);
std::unique_ptr<Stage> make_twists_stage(TwistsOptions options);
StageInfo twists_stage_info();

}  // namespace skelpipe
