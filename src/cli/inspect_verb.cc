// skelpipe inspect FILE: what a glTF file holds, for people (text) and scripts (--json).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/common.h"
#include "cli/verbs.h"
#include "skelpipe/model/hierarchy.h"

namespace skelpipe::cli {
namespace {

using nlohmann::json;

// The key rate of an animation: 1 / the median spacing of its key times, rounded to 1e-3 Hz; 0
// with fewer than two keys.
double detected_rate(const Animation& a) {
  std::vector<double> spacing;
  for (const Sampler& s : a.samplers)
    for (std::size_t k = 1; k < s.times.size(); ++k) spacing.push_back(s.times[k] - s.times[k - 1]);
  if (spacing.empty()) return 0.0;
  auto mid = spacing.begin() + static_cast<std::ptrdiff_t>(spacing.size() / 2);
  std::nth_element(spacing.begin(), mid, spacing.end());
  return std::round(1000.0 / *mid) / 1000.0;
}

// The animation's channels as the file has them (modeled and passed through), and its bytes:
// every accessor its samplers use, counted once.
json channel_list(const io::Asset& asset, const Animation& a, std::size_t& bytes) {
  json list = json::array();
  std::set<int> accessors;
  bytes = 0;
  for (const io::ChannelInfo& c : io::describe_channels(asset, a.source_index)) {
    for (int acc : {c.input, c.output})
      if (acc >= 0 && accessors.insert(acc).second) bytes += io::accessor_bytes(asset, acc);
    const bool node = c.node >= 0 && static_cast<std::size_t>(c.node) < asset.scene.nodes.size();
    list.push_back({{"channel", c.channel},
                    {"node", node ? json(c.node) : json(nullptr)},
                    {"target", node ? asset.scene.node(NodeId(c.node)).name : c.pointer},
                    {"path", c.path},
                    {"passthrough", !c.modeled},
                    {"keys", c.keys},
                    {"start", c.start},
                    {"end", c.end},
                    {"interpolation", c.interpolation},
                    {"bytes", c.bytes}});
  }
  return list;
}

json describe(const io::Asset& asset, const std::vector<std::size_t>& chosen, bool with_channels) {
  const Scene& scene = asset.scene;
  json out;
  out["file"] = asset.path.string();
  out["nodes"] = scene.nodes.size();
  out["scenes"] = json::array();
  for (std::size_t s = 0; s < scene.scenes.size(); ++s) {
    json roots = json::array();
    for (NodeId r : scene.scenes[s]) roots.push_back(r.value);
    out["scenes"].push_back({{"index", s}, {"roots", roots}, {"default", static_cast<int>(s) == scene.default_scene}});
  }
  out["skins"] = json::array();
  for (std::size_t s = 0; s < scene.skins.size(); ++s) {
    const Skin& skin = scene.skins[s];
    // The joint tree in hierarchy order (depth first from the joints whose parent is not a joint
    // of this skin), with depth counted inside the skin.
    std::vector<int> joint_of(scene.nodes.size(), -1);
    for (std::size_t j = 0; j < skin.joints.size(); ++j)
      joint_of[static_cast<std::size_t>(skin.joints[j].value)] = static_cast<int>(j);
    json joints = json::array();
    int max_depth = 0;
    std::vector<std::pair<NodeId, int>> stack;  // (node, depth), iterative: rigs can be deep
    for (auto it = skin.joints.rbegin(); it != skin.joints.rend(); ++it) {
      NodeId parent = scene.node(*it).parent;
      bool root = true;
      for (NodeId p = parent; p.valid(); p = scene.node(p).parent)
        if (joint_of[static_cast<std::size_t>(p.value)] >= 0) { root = false; break; }
      if (root) stack.emplace_back(*it, 0);
    }
    std::vector<bool> listed(scene.nodes.size(), false);
    while (!stack.empty()) {
      auto [id, d] = stack.back();
      stack.pop_back();
      const int j = joint_of[static_cast<std::size_t>(id.value)];
      if (j >= 0 && !listed[static_cast<std::size_t>(id.value)]) {
        listed[static_cast<std::size_t>(id.value)] = true;
        max_depth = std::max(max_depth, d);
        NodeId parent = scene.node(id).parent;
        joints.push_back({{"joint", j}, {"node", id.value}, {"name", scene.node(id).name}, {"depth", d},
                          {"parent_node", parent.valid() ? json(parent.value) : json(nullptr)}});
      }
      const auto& children = scene.node(id).children;
      for (auto c = children.rbegin(); c != children.rend(); ++c)
        stack.emplace_back(*c, j >= 0 ? d + 1 : d);
    }
    out["skins"].push_back({{"index", s},
                            {"name", skin.name},
                            {"joint_count", skin.joints.size()},
                            {"skeleton", skin.skeleton.valid() ? json(skin.skeleton.value) : json(nullptr)},
                            {"max_depth", max_depth},
                            {"joints", joints}});
  }
  out["animation_count"] = scene.animations.size();  // "animations" lists the chosen ones
  out["animations"] = json::array();
  for (std::size_t i : chosen) {
    const Animation& a = scene.animations[i];
    json keys = json::object(), channels = json::object();
    std::map<std::string, int> interpolation;
    for (const Channel& c : a.channels) {
      const Sampler& s = a.samplers[static_cast<std::size_t>(c.sampler)];
      std::string path(to_string(c.path));
      keys[path] = keys.value(path, 0) + static_cast<int>(s.key_count());
      channels[path] = channels.value(path, 0) + 1;
      ++interpolation[std::string(to_string(s.interpolation))];
    }
    const io::ClipTimes times = io::clip_times(asset, a);
    std::size_t bytes = 0;
    json list = channel_list(asset, a, bytes);
    out["animations"].push_back({{"index", i},
                                 {"name", a.name},
                                 {"start", times.start},
                                 {"end", times.end},
                                 {"duration", times.duration()},
                                 {"bytes", bytes},
                                 {"channels", a.channels.size()},
                                 {"passthrough_channels", io::passthrough_channel_count(asset, a.source_index)},
                                 {"channels_per_path", channels},
                                 {"keys_per_path", keys},
                                 {"interpolation", interpolation},
                                 {"key_rate_hz", detected_rate(a)}});
    if (with_channels) out["animations"].back()["channel_list"] = std::move(list);
  }
  json kinds = {{"float", 0}, {"normalized", 0}, {"integer", 0}, {"sparse", 0}};
  for (const io::AccessorInfo& info : io::describe_accessors(asset)) {
    if (info.sparse) kinds["sparse"] = kinds["sparse"].get<int>() + 1;
    const char* kind = info.component_type == "FLOAT" ? "float" : info.normalized ? "normalized" : "integer";
    kinds[kind] = kinds[kind].get<int>() + 1;
  }
  out["accessors"] = kinds;
  out["warnings"] = asset.warnings;
  return out;
}

void print_text(const json& d) {
  std::printf("%s\n", d["file"].get<std::string>().c_str());
  std::printf("  nodes: %zu, scenes: %zu, skins: %zu, animations: %zu\n", d["nodes"].get<std::size_t>(),
              d["scenes"].size(), d["skins"].size(), d["animation_count"].get<std::size_t>());
  const json& acc = d["accessors"];
  std::printf("  accessors: %d float, %d normalized, %d integer, %d sparse\n", acc["float"].get<int>(),
              acc["normalized"].get<int>(), acc["integer"].get<int>(), acc["sparse"].get<int>());
  for (const json& skin : d["skins"]) {
    std::printf("\nskin %zu \"%s\": %s, depth %d, skeleton %s\n", skin["index"].get<std::size_t>(),
                skin["name"].get<std::string>().c_str(), counted(skin["joint_count"].get<std::size_t>(), "joint").c_str(),
                skin["max_depth"].get<int>(),
                skin["skeleton"].is_null() ? "(none)" : std::to_string(skin["skeleton"].get<int>()).c_str());
    for (const json& j : skin["joints"])
      std::printf("  %*s%s  (joint %zu, node %d)\n", 2 * j["depth"].get<int>(), "",
                  j["name"].get<std::string>().c_str(), j["joint"].get<std::size_t>(), j["node"].get<int>());
  }
  for (const json& a : d["animations"]) {
    // Clips play from t = 0 (glTF timeline): the duration is the last key time.
    std::printf("\nanimation %zu \"%s\": %.4f s (keys from %.4f), %s", a["index"].get<std::size_t>(),
                a["name"].get<std::string>().c_str(), a["duration"].get<double>(), a["start"].get<double>(),
                counted(a["channels"].get<std::size_t>(), "channel").c_str());
    if (a["passthrough_channels"].get<int>() > 0)
      std::printf(" + %d passed through", a["passthrough_channels"].get<int>());
    std::printf(", %zu bytes", a["bytes"].get<std::size_t>());
    if (a["key_rate_hz"].get<double>() > 0) std::printf(", key rate %.3f Hz", a["key_rate_hz"].get<double>());
    std::printf("\n");
    for (auto& [path, keys] : a["keys_per_path"].items()) {
      const int channels = a["channels_per_path"][path].get<int>();
      std::printf("  %-12s %5d %-8s %8d %s\n", path.c_str(), channels, channels == 1 ? "channel" : "channels",
                  keys.get<int>(), keys.get<int>() == 1 ? "key" : "keys");
    }
    std::string interp;
    for (auto& [name, n] : a["interpolation"].items())
      interp += (interp.empty() ? "" : ", ") + name + " x" + std::to_string(n.get<int>());
    if (!interp.empty()) std::printf("  interpolation: %s\n", interp.c_str());
    if (!a.contains("channel_list")) continue;
    int width = 6;  // "target"
    for (const json& c : a["channel_list"])
      width = std::max(width, static_cast<int>(c["target"].get<std::string>().size()) + 2);
    std::printf("  %7s  %-*s  %-11s  %7s  %-11s  %9s  %s\n", "channel", width, "target", "path", "keys",
                "interp", "bytes", "keys from/to (s)");
    for (const json& c : a["channel_list"]) {
      const std::string target = c["node"].is_null() ? c["target"].get<std::string>()
                                                     : "\"" + c["target"].get<std::string>() + "\"";
      std::string path = c["path"].get<std::string>();
      if (c["passthrough"].get<bool>()) path += "*";
      std::printf("  %7d  %-*s  %-11s  %7zu  %-11s  %9zu  %.4f to %.4f\n", c["channel"].get<int>(), width,
                  target.c_str(), path.c_str(), c["keys"].get<std::size_t>(),
                  c["interpolation"].get<std::string>().c_str(), c["bytes"].get<std::size_t>(),
                  c["start"].get<double>(), c["end"].get<double>());
    }
    if (a["passthrough_channels"].get<int>() > 0) std::printf("  * passed through unchanged\n");
  }
}

}  // namespace

VerbRun add_inspect_verb(CLI::App& app) {
  struct Args {
    std::string file;
    std::string animation = "all";
    bool channels = false;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("inspect", "Show the scenes, skins and animations of a glTF file");
  cmd->add_option("FILE", args->file, "input .gltf or .glb")->required();
  cmd->add_option("--animation", args->animation, "show only this animation: index, name, or 'all'")
      ->capture_default_str();
  cmd->add_flag("--channels", args->channels,
                "list each animation's channels: target, path, keys, interpolation, bytes, key times");
  cmd->add_flag("--json", args->json, "print JSON instead of text");
  cmd->footer(
      "An animation's duration is its last key time (glTF clips play from t = 0), the number "
      "`sample` and `validate` use too; 'keys from' is its first key time. Both count every "
      "channel, KHR_animation_pointer ones included. Bytes: the data of the accessors its samplers "
      "use, each counted once.\n\n"
      "Examples:\n  skelpipe inspect walk.glb\n  skelpipe inspect walk.glb --animation run --channels\n"
      "  skelpipe inspect walk.glb --json | jq '.animations[].duration'");
  return [args] {
    auto asset = load(args->file);
    if (!asset) return kExitDataError;
    auto chosen = select_animations(*asset, args->animation);
    if (!chosen) return kExitDataError;
    json d = describe(*asset, *chosen, args->channels);
    if (args->json) {
      std::cout << d.dump(2, ' ', false, json::error_handler_t::replace) << "\n";
    } else {
      print_warnings(*asset);
      print_text(d);
    }
    return kExitOk;
  };
}

}  // namespace skelpipe::cli
