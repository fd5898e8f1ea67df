#include "cli/common.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <iostream>

#include "cli/verbs.h"
#include "skelpipe/io/asset_files.h"

namespace skelpipe::cli {

void print_error(const Error& error) { std::cerr << "error: " << error.message() << "\n"; }

void print_warnings(const io::Asset& asset) {
  for (const std::string& w : asset.warnings)
    std::cerr << "warning: " << asset.path.string() << ": " << w << "\n";
}

void print_warnings(const StageReport& report, const std::filesystem::path& file) {
  for (const StageWarning& w : report.warnings)
    std::cerr << to_string(w.severity) << ": " << file.string() << ": " << w.text() << "\n";
}

std::optional<io::Asset> load(const std::string& path) {
  auto asset = io::read_gltf(path);
  if (!asset) {
    print_error(asset.error());
    return std::nullopt;
  }
  return std::move(*asset);
}

std::optional<io::Asset> load_input(const std::string& in, const std::string& out, int& exit_code) {
  // A usage error, said before the input is read and a stage runs (as the writer would refuse it).
  std::string ext = std::filesystem::path(out).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext != ".glb" && ext != ".gltf") {
    print_error(fail(out, ": OUT must end in .glb or .gltf"));
    exit_code = kExitUsageError;
    return std::nullopt;
  }
  auto asset = load(in);
  if (!asset) {
    exit_code = kExitDataError;
    return std::nullopt;
  }
  if (Status s = io::check_write(*asset, out); !s) {
    print_error(s.error());
    exit_code = kExitUsageError;
    return std::nullopt;
  }
  print_warnings(*asset);
  return asset;
}

std::optional<std::vector<std::size_t>> select_animations(const io::Asset& asset,
                                                          const std::string& which) {
  const std::vector<Animation>& animations = asset.scene.animations;
  std::vector<std::size_t> chosen;
  if (which == "all") {
    for (std::size_t i = 0; i < animations.size(); ++i) chosen.push_back(i);
    return chosen;
  }
  std::size_t index = 0;
  auto r = std::from_chars(which.data(), which.data() + which.size(), index);
  const bool numeric = r.ec == std::errc() && r.ptr == which.data() + which.size();
  for (std::size_t i = 0; i < animations.size(); ++i)
    if ((numeric && i == index) || (!numeric && animations[i].name == which)) chosen.push_back(i);
  if (!chosen.empty()) return chosen;
  std::string names;
  for (const Animation& a : animations) names += (names.empty() ? "" : ", ") + ("\"" + a.name + "\"");
  print_error(fail(asset.path.string(), ": no animation ", which, " (", animations.size(),
                   animations.size() == 1 ? " animation: " : " animations: ",
                   names.empty() ? "none" : names, ")"));
  return std::nullopt;
}

bool may_write(const std::filesystem::path& path, std::string_view role, std::span<const NamedFile> reads,
               std::span<const NamedFile> writes) {
  std::vector<NamedFile> all(writes.begin(), writes.end());
  all.push_back({path, std::string(role)});
  if (auto clash = find_write_clash(reads, all)) {
    print_error(Error(*clash));
    return false;
  }
  return true;
}

void append_json_string(std::string& out, std::string_view s) {
  out.push_back('"');
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20) {
          static constexpr char kHex[] = "0123456789abcdef";
          out += "\\u00";
          out.push_back(kHex[c >> 4]);
          out.push_back(kHex[c & 15]);
        } else {
          out.push_back(static_cast<char>(c));
        }
    }
  }
  out.push_back('"');
}

}  // namespace skelpipe::cli
