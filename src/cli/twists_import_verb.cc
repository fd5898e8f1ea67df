// skelpipe twists import POSES.npz --skeleton CHARACTER.glb --out CLIP.glb: SMPL / AMASS poses (or
// skelpipe's own twists export) as a new animation on a character (kin/pose_import.h).
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/common.h"
#include "cli/numbers.h"
#include "cli/verbs.h"
#include "skelpipe/io/array_file.h"
#include "skelpipe/io/asset_files.h"
#include "skelpipe/io/gltf_writer.h"
#include "skelpipe/kin/pose_import.h"
#include "skelpipe/kin/skeleton.h"
#include "skelpipe/sample/pose.h"
#include "skelpipe/stages/joint_map_file.h"

namespace skelpipe::cli {
namespace {

inline constexpr double kMaxImportFps = 100000;  // as `sample --fps`

struct ImportArgs {
  std::string poses, skeleton, out, joint_map, up, name, skin;
  double fps = 0;
  CLI::Option* fps_option = nullptr;
};

// --skin: an index or a skin's name; by default the first skin.
std::optional<int> choose_skin(const io::Asset& asset, const std::string& which) {
  const std::vector<Skin>& skins = asset.scene.skins;
  if (skins.empty()) {
    print_error(fail(asset.path.string(), ": no skin to put the poses on (the character has no skeleton)"));
    return std::nullopt;
  }
  if (which.empty()) return 0;
  for (std::size_t i = 0; i < skins.size(); ++i)
    if (skins[i].name == which || std::to_string(i) == which) return static_cast<int>(i);
  std::string names;
  for (std::size_t i = 0; i < skins.size(); ++i)
    names += (i ? ", " : "") + std::to_string(i) + " \"" + skins[i].name + "\"";
  print_error(fail(asset.path.string(), ": no skin ", which, " (", counted(skins.size(), "skin"), ": ", names, ")"));
  return std::nullopt;
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s.empty() ? "none" : s;
}

int run_import(const ImportArgs& a) {
  PoseReadOptions read_options;
  if (a.fps_option->count() > 0) read_options.fps = a.fps;
  std::optional<UpAxis> up;
  if (!a.up.empty()) up = parse_up_axis(a.up);
  std::optional<JointMap> map;
  if (!a.joint_map.empty()) {
    auto m = read_joint_map(a.joint_map);
    if (!m) {
      print_error(m.error());
      return kExitUsageError;
    }
    map = std::move(*m);
  }
  int exit_code = kExitOk;
  auto asset = load_input(a.skeleton, a.out, exit_code);
  if (!asset) return exit_code;
  std::vector<NamedFile> other_reads = {{a.poses, "pose file " + a.poses}};
  if (map) other_reads.push_back({a.joint_map, "joint map " + a.joint_map});
  if (Status s = io::check_write(*asset, a.out, other_reads); !s) {
    print_error(s.error());
    return kExitUsageError;
  }
  auto skin = choose_skin(*asset, a.skin);
  if (!skin) return kExitDataError;
  auto skeleton = make_skeleton(asset->scene, *skin);
  if (!skeleton) {
    print_error(skeleton.error().at(a.skeleton));
    return kExitDataError;
  }

  auto arrays = io::read_array_file(a.poses);
  if (!arrays) {
    print_error(arrays.error());
    return kExitDataError;
  }
  auto track = read_pose_track(*arrays, read_options);
  if (!track) {
    print_error(track.error().at(a.poses));
    return kExitDataError;
  }
  // A map entry that names no joint of the file or the rig is a mistake in the configuration.
  if (map) {
    if (auto m = match_joints(*skeleton, track->joint_names, &*map); !m) {
      print_error(m.error().at(a.poses));
      return kExitUsageError;
    }
  }
  PoseImportOptions options;
  options.name = a.name.empty() ? std::filesystem::path(a.poses).stem().string() : a.name;
  options.up = up;
  options.joint_map = map ? &*map : nullptr;
  options.height = skeleton_height(asset->scene);
  PoseImportReport report;
  auto animation = import_pose_track(*skeleton, *track, options, report);
  if (!animation) {
    print_error(animation.error().at(a.poses));
    return kExitDataError;
  }
  for (const Animation& existing : asset->scene.animations)
    if (existing.name == options.name)
      report.warnings.push_back(a.skeleton + " already has an animation \"" + options.name +
                                "\"; the new one is added beside it (--name gives it another)");
  asset->scene.animations.push_back(std::move(*animation));
  for (const std::string& w : track->warnings) std::cerr << "warning: " << a.poses << ": " << w << "\n";
  for (const std::string& w : report.warnings) std::cerr << "warning: " << a.poses << ": " << w << "\n";
  auto written = io::write_gltf(*asset, a.out);
  if (!written) {
    print_error(written.error());
    return kExitDataError;
  }
  for (const std::string& w : written->warnings) std::cerr << "warning: " << a.out << ": " << w << "\n";

  const PoseTrack& t = *track;
  std::cout << a.poses << ": " << t.layout << ", " << counted(t.frames, "frame") << " (" << t.times.front()
            << " to " << t.times.back() << " s), " << counted(t.joints(), "joint") << ", reference "
            << to_string(t.reference) << ", up " << to_string(report.up) << "\n";
  if (!t.ignored.empty()) std::cout << "ignored arrays: " << joined(t.ignored) << "\n";
  std::vector<std::string> pairs;
  for (const auto& [fi, rj] : report.matched) {
    const std::string& file = t.joint_names[static_cast<std::size_t>(fi)];
    const std::string rig = export_joint_name(*skeleton, static_cast<std::size_t>(rj));
    pairs.push_back(file == rig ? file : file + " -> " + rig);
  }
  std::cout << "matched " << counted(report.matched.size(), "joint") << ": " << joined(pairs) << "\n";
  std::cout << "file joints without a rig joint (" << report.file_unmatched.size()
            << "): " << joined(report.file_unmatched) << "\n";
  std::cout << "rig joints without a file joint, kept at rest (" << report.rig_unmatched.size()
            << "): " << joined(report.rig_unmatched) << "\n";
  if (!report.at_rest.empty()) {
    std::vector<std::string> names;
    for (int j : report.at_rest) names.push_back(export_joint_name(*skeleton, static_cast<std::size_t>(j)));
    std::cout << "matched joints that only hold their rest rotation, left without a channel (" << names.size()
              << "): " << joined(names) << "\n";
  }
  if (report.root_rig_joint >= 0)
    std::cout << "root motion on " << export_joint_name(*skeleton, static_cast<std::size_t>(report.root_rig_joint)) << "\n";
  std::cout << "animations[" << asset->scene.animations.size() - 1 << "] \"" << options.name << "\": "
            << counted(asset->scene.animations.back().channels.size(), "channel") << "\n";
  std::cout << "wrote " << a.out << " (" << written->bytes << " bytes)\n";
  return kExitOk;
}

}  // namespace

VerbRun add_twists_import_verb(CLI::App& twists) {
  auto args = std::make_shared<ImportArgs>();
  CLI::App* cmd = twists.add_subcommand(
      "import", "Add SMPL / AMASS poses (or a skelpipe twists export) to a character as a new animation");
  cmd->add_option("POSES", args->poses, "pose file: .npz (AMASS SMPL-H / SMPL-X, SMPL, skelpipe) or .json")
      ->required();
  cmd->add_option("--skeleton", args->skeleton, "the character (.gltf or .glb) whose skin the poses drive")
      ->required();
  cmd->add_option("--out", args->out, "output .gltf (+ .bin beside it) or .glb: the character plus the clip")
      ->required();
  args->fps_option = add_number_option(
      *cmd, "--fps", args->fps,
      {.doc = "frame rate of the poses, over the file's mocap_framerate (not its `times`)", .unit = "Hz",
       .min = 0, .max = kMaxImportFps, .min_exclusive = true});
  cmd->add_option("--joint-map", args->joint_map,
                  "YAML map of pose-file joint names to rig joint names or node indices (pelvis: Hips)");
  cmd->add_option("--up", args->up, "up axis of the file's world; default: the file's `up`, z for AMASS")
      ->check(CLI::IsMember({"y", "z"}));
  cmd->add_option("--name", args->name, "name of the new animation; default: the pose file's stem");
  cmd->add_option("--skin", args->skin, "skin to drive: index or name; default: the first");
  cmd->footer(
      "Layouts: AMASS SMPL-H (poses [N, 156], trans, mocap_framerate), AMASS SMPL-X (poses [N, 165] or "
      "root_orient, pose_body, pose_jaw, pose_eye, pose_hand; mocap_frame_rate), SMPL (poses [N, 72]), "
      "and skelpipe's own export (joint_names, reference, up, poses [F, 3J]). AMASS poses are "
      "world_aligned in a Z-up world: with up z the root's rotation and its position J0 + trans turn by "
      "-90 deg about X into glTF's Y-up (J0: the root joint's rest position). Joints match by name, "
      "ignoring case and separators (Left_Hip = left-hip = lefthip), or through --joint-map; joints "
      "without a match keep their rest pose and are listed. Everything else of CHARACTER is kept. Exit 1: "
      "a pose file or character that cannot be used; 2: bad flags, a bad joint map, or an --out that "
      "would replace an input.\n\n"
      "Examples:\n  skelpipe twists import walk_poses.npz --skeleton smpl.glb --out walk.glb\n"
      "  skelpipe twists import dance_stageii.npz --skeleton hero.glb --joint-map hero_map.yaml --out dance.glb");
  return [args] { return run_import(*args); };
}

}  // namespace skelpipe::cli
