// skelpipe sample FILE: joint transforms at chosen times, as JSON (format skelpipe-samples/1).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>

#include "cli/common.h"
#include "cli/numbers.h"
#include "cli/verbs.h"
#include "skelpipe/io/asset_files.h"
#include "skelpipe/io/atomic_file.h"
#include "skelpipe/model/hierarchy.h"
#include "skelpipe/sample/clip_frames.h"

namespace skelpipe::cli {
namespace {

struct Args {
  std::string file;
  std::string animation = "all";
  double fps = 0;
  std::vector<double> times;  // --times
  bool keys = false;
  bool world_matrix = false;
  std::string out;
};

// Highest --fps: a sample every 10 us (float key times near 1 s are 6e-8 s apart).
constexpr double kMaxSampleFps = 100000;
// Most samples (times x nodes) one run may ask for, over all the animations it samples: each
// takes about 600 bytes of arrays and JSON text while the output is built, so a run stays under
// about 600 MB (a 60-joint rig for 4.6 minutes at 60 fps).
constexpr double kMaxSamples = 1e6;

// How many times sample_times() makes for a clip of duration `end` with `keys` key times:
// floor(end * fps) + 1 grid times plus the end; 2k - 1 times for k keys.
double sample_time_count(double end, std::size_t keys, const Args& args) {
  return args.keys ? 2.0 * static_cast<double>(keys)
         : args.fps > 0 ? std::floor(end * args.fps) + 2
                        : static_cast<double>(args.times.size());
}

// The times to sample one animation at, per the chosen mode; `end` is the clip's duration, `keys`
// its key times (io::clip_key_times, read for --keys only).
std::vector<double> sample_times(const std::vector<double>& keys, double end, const Args& args,
                                 const std::vector<double>& list) {
  std::vector<double> times;
  if (args.keys) {
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (i > 0) times.push_back(0.5 * (keys[i - 1] + keys[i]));
      times.push_back(keys[i]);
    }
  } else if (args.fps > 0) {
    // i / fps from t = 0 (where players start a clip) to the last key, then the exact end. An end
    // within a thousandth of a frame of the last grid time replaces it rather than adding a
    // near-duplicate sample (float key times rarely land exactly on i / fps).
    const auto frames = static_cast<std::size_t>(std::floor(end * args.fps));
    for (std::size_t i = 0; i <= frames; ++i) times.push_back(static_cast<double>(i) / args.fps);
    const double on_grid = 1e-3 / args.fps;
    if (end - times.back() <= on_grid) times.back() = end;
    else times.push_back(end);
  } else {
    for (double t : list) times.push_back(std::clamp(t, 0.0, end));
  }
  return times;
}

void append_vec(std::string& out, const double* v, int n) {
  out.push_back('[');
  for (int i = 0; i < n; ++i) {
    if (i) out.push_back(',');
    append_number(out, v[i]);
  }
  out.push_back(']');
}

template <typename F>
void append_series(std::string& out, const char* key, std::size_t count, int n, F value) {
  out += "\"";
  out += key;
  out += "\":[";
  double v[16];
  for (std::size_t i = 0; i < count; ++i) {
    if (i) out.push_back(',');
    value(i, v);
    append_vec(out, v, n);
  }
  out.push_back(']');
}

// The nodes `sample` reports for a file without skins: every node a channel of the chosen
// animations targets, in node order.
std::vector<std::size_t> animated_nodes(const Scene& scene, const std::vector<std::size_t>& chosen) {
  std::vector<bool> animated(scene.nodes.size(), false);
  for (std::size_t a : chosen)
    for (const Channel& c : scene.animations[a].channels)
      if (c.node.valid() && static_cast<std::size_t>(c.node.value) < animated.size())
        animated[static_cast<std::size_t>(c.node.value)] = true;
  std::vector<std::size_t> nodes;
  for (std::size_t n = 0; n < animated.size(); ++n)
    if (animated[n]) nodes.push_back(n);
  return nodes;
}

void append_node_list(std::string& out, const Scene& scene, const std::vector<std::size_t>& nodes) {
  for (std::size_t j = 0; j < nodes.size(); ++j) {
    out += j ? ",{\"node\":" : "{\"node\":";
    out += std::to_string(nodes[j]) + ",\"name\":";
    append_json_string(out, scene.nodes[nodes[j]].name);
    out += "}";
  }
}

}  // namespace

VerbRun add_sample_verb(CLI::App& app) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "sample", "Sample animations at chosen times: joints' world and local transforms as JSON");
  cmd->add_option("FILE", args->file, "input .gltf or .glb")->required();
  cmd->add_option("--animation", args->animation, "animation index, name, or 'all'")
      ->capture_default_str();
  auto* fps = add_number_option(*cmd, "--fps", args->fps,
                                {.doc = "sample i/N from 0 to the clip's last key, plus the exact end",
                                 .unit = "Hz", .min = 0, .max = kMaxSampleFps, .min_exclusive = true});
  auto* times = add_numbers_option(*cmd, "--times", args->times,
                                   {.doc = "comma-separated times, clamped to [0, end]", .unit = "s"});
  auto* keys = cmd->add_flag("--keys", args->keys,
                             "every key time of the animation (KHR_animation_pointer channels' "
                             "too) and the midpoints between");
  fps->excludes(times)->excludes(keys);
  times->excludes(keys);
  cmd->add_flag("--world-matrix", args->world_matrix,
                "also output world_matrix: model_T_joint (model_T_node), 16 numbers column-major");
  cmd->add_option("--out", args->out, "write the JSON here (atomically) instead of stdout");
  cmd->footer(
      "Interpolation is glTF 2.0 Appendix C (STEP, LINEAR with slerp, CUBICSPLINE Hermite), clamped "
      "outside the keys; world transforms are forward kinematics from the scene roots. Joints are "
      "listed per skin in skin.joints order; rotations are [x, y, z, w]. A clip lasts until its "
      "last key time (glTF clips play from t = 0), as `inspect` shows.\n"
      "world_position is the translation of the world matrix. world_rotation is the product of the "
      "local rotations from the root down: the rotation of the world matrix when every ancestor's "
      "scale is uniform and positive, but not under non-uniform or negative ancestor scale, where "
      "the world matrix holds shear or a reflection; --world-matrix gives the matrix itself.\n"
      "A file without skins gets a warning, and the nodes the animations target are sampled "
      "instead (\"nodes\" in place of the skins' joints).\n\n"
      "Examples:\n  skelpipe sample walk.glb --fps 30\n"
      "  skelpipe sample walk.glb --animation run --times 0,0.5,1 --out run.json");
  return [args, fps, times, keys] {
    if (!*fps && !*times && !*keys) {
      print_error(fail("sample: choose one of --fps N, --times T1,T2,... or --keys"));
      return kExitUsageError;
    }
    auto asset = load(args->file);
    if (!asset) return kExitDataError;
    if (!args->out.empty() && !may_write(args->out, "sample --out", io::asset_files(*asset))) return kExitUsageError;
    print_warnings(*asset);
    const Scene& scene = asset->scene;

    auto selected = select_animations(*asset, args->animation);
    if (!selected) return kExitDataError;
    const std::vector<std::size_t>& chosen = *selected;

    // The nodes whose values are written: the joints of every skin or, in a file without skins,
    // the nodes the animations target. slot[node] numbers them; values are stored [time][slot].
    std::vector<int> slot(scene.nodes.size(), -1);
    std::vector<std::size_t> sampled;
    for (NodeId j : joint_nodes(scene)) {
      slot[static_cast<std::size_t>(j.value)] = static_cast<int>(sampled.size());
      sampled.push_back(static_cast<std::size_t>(j.value));
    }
    const bool node_mode = scene.skins.empty();
    if (node_mode) {
      sampled = animated_nodes(scene, chosen);
      std::cerr << "warning: " << args->file << ": no skins: sampling the " << counted(sampled.size(), "node")
                << " the animations target instead (\"nodes\" in the output)\n";
    }

    // The whole request is bounded before anything is sampled (--fps on a long clip, --keys on
    // a huge file, all of a file's animations at once).
    // Each clip's duration and (for --keys) key times are read once, here, for the bound and
    // for sampling.
    double requested = 0;
    std::vector<io::ClipTimes> clips;
    std::vector<std::vector<double>> key_times(chosen.size());
    for (std::size_t n = 0; n < chosen.size(); ++n) {
      const Animation& a = scene.animations[chosen[n]];
      clips.push_back(io::clip_times(*asset, a));
      if (args->keys) key_times[n] = io::clip_key_times(*asset, a);
      requested += sample_time_count(clips[n].duration(), key_times[n].size(), *args) *
                   static_cast<double>(std::max<std::size_t>(sampled.size(), 1));
    }
    if (requested > kMaxSamples) {
      const std::string flag = args->keys ? "--keys" : args->fps > 0 ? "--fps" : "--times";
      print_error(fail("sample: ", flag, ": ", counted(chosen.size(), "animation"), " x ",
                       counted(sampled.size(), "node"), " would take ", requested,
                       " samples; the limit is ", kMaxSamples, " (lower --fps, or choose --animation)"));
      return kExitUsageError;
    }

    std::string out = "{\"format\":\"skelpipe-samples/1\",\"source\":";
    append_json_string(out, args->file);
    out += ",\"skins\":[";
    for (std::size_t s = 0; s < scene.skins.size(); ++s) {
      const Skin& skin = scene.skins[s];
      out += s ? ",{" : "{";
      out += "\"index\":" + std::to_string(s) + ",\"name\":";
      append_json_string(out, skin.name);
      out += ",\"joints\":[";
      std::vector<std::size_t> joints;
      for (NodeId j : skin.joints) joints.push_back(static_cast<std::size_t>(j.value));
      append_node_list(out, scene, joints);
      out += "]}";
    }
    out += "]";
    if (node_mode) {
      out += ",\"nodes\":[";
      append_node_list(out, scene, sampled);
      out += "]";
    }
    out += ",\"animations\":[";
    std::vector<NodeId> sampled_ids;
    for (std::size_t node : sampled) sampled_ids.push_back(NodeId(static_cast<std::int32_t>(node)));
    const std::size_t nodes = sampled.size();
    ClipFrames frames;  // every time sampled once, kept for the output
    for (std::size_t n = 0; n < chosen.size(); ++n) {
      const Animation& a = scene.animations[chosen[n]];
      const io::ClipTimes& clip = clips[n];
      std::vector<double> ts = sample_times(key_times[n], clip.duration(), *args, args->times);
      sample_clip(scene, &a, ts, sampled_ids, frames, ClipFrameParts{.world_matrices = args->world_matrix});
      // The series of slot k, as members of one JSON object.
      auto append_slot = [&](std::size_t k) {
        auto vec3 = [&](const std::vector<Vec3>& v) {
          return [&v, &frames, k](std::size_t i, double* o) {
            const Vec3& p = v[frames.at(i, k)];
            o[0] = p.x, o[1] = p.y, o[2] = p.z;
          };
        };
        auto quat = [&](const std::vector<Quat>& v) {
          return [&v, &frames, k](std::size_t i, double* o) {
            const Quat& q = v[frames.at(i, k)];
            o[0] = q.x, o[1] = q.y, o[2] = q.z, o[3] = q.w;
          };
        };
        append_series(out, "world_position", ts.size(), 3, vec3(frames.world_position));
        out += ",";
        append_series(out, "world_rotation", ts.size(), 4, quat(frames.world_rotation));
        out += ",";
        append_series(out, "local_rotation", ts.size(), 4, quat(frames.rotation));
        out += ",";
        append_series(out, "local_translation", ts.size(), 3, vec3(frames.translation));
        out += ",";
        append_series(out, "local_scale", ts.size(), 3, vec3(frames.scale));
        if (args->world_matrix) {
          out += ",";
          append_series(out, "world_matrix", ts.size(), 16, [&](std::size_t i, double* o) {
            const Mat4& m = frames.model_T_node[frames.at(i, k)];  // GLM is column-major: m[column][row]
            for (int c = 0; c < 4; ++c)
              for (int r = 0; r < 4; ++r) o[4 * c + r] = m[c][r];
          });
        }
      };
      out += n ? ",{" : "{";
      out += "\"index\":" + std::to_string(chosen[n]) + ",\"name\":";
      append_json_string(out, a.name);
      out += ",\"start\":";
      append_number(out, clip.start);
      out += ",\"end\":";
      append_number(out, clip.end);
      out += ",\"duration\":";  // Animation::duration(): players start every clip at t = 0
      append_number(out, clip.duration());
      out += ",\"times\":";
      append_vec(out, ts.data(), static_cast<int>(ts.size()));
      out += ",\"skins\":[";
      for (std::size_t s = 0; s < scene.skins.size(); ++s) {
        out += s ? ",{\"joints\":[" : "{\"joints\":[";
        const Skin& skin = scene.skins[s];
        for (std::size_t j = 0; j < skin.joints.size(); ++j) {
          out += j ? ",{" : "{";
          append_slot(static_cast<std::size_t>(slot[static_cast<std::size_t>(skin.joints[j].value)]));
          out += "}";
        }
        out += "]}";
      }
      out += "]";
      if (node_mode) {
        out += ",\"nodes\":[";
        for (std::size_t k = 0; k < nodes; ++k) {
          out += k ? ",{" : "{";
          append_slot(k);
          out += "}";
        }
        out += "]";
      }
      out += "}";
    }
    out += "]}\n";
    if (args->out.empty()) {
      std::cout << out;
      return kExitOk;
    }
    if (Status s = io::write_file_atomic(args->out, out); !s) {
      print_error(s.error());
      return kExitDataError;
    }
    return kExitOk;
  };
}

}  // namespace skelpipe::cli
