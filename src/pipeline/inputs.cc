#include "skelpipe/pipeline/inputs.h"

#include <algorithm>
#include <set>

#include "skelpipe/stages/option_reader.h"

namespace skelpipe {
namespace {

bool is_gltf(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".gltf" || ext == ".glb";
}

// Unreadable folders are skipped rather than ending the walk early without a word.
constexpr auto kWalk = std::filesystem::directory_options::skip_permission_denied;

bool has_glob(std::string_view s) { return s.find_first_of("*?[") != std::string_view::npos; }

}  // namespace


Result<std::vector<std::filesystem::path>> expand_inputs(std::span<const std::string> entries,
                                                         const std::filesystem::path& base) {
  std::set<std::filesystem::path> found;
  for (const std::string& entry : entries) {
    std::filesystem::path path(entry);
    if (path.is_relative()) path = base / path;
    path = path.lexically_normal();
    std::size_t before = found.size();
    std::error_code ec;
    if (!has_glob(entry) || std::filesystem::is_regular_file(path, ec)) {  // a file named "a[1].glb" is a file
      if (std::filesystem::is_directory(path, ec)) {
        for (auto it = std::filesystem::recursive_directory_iterator(path, kWalk, ec);
             !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec))
          if (it->is_regular_file(ec) && is_gltf(it->path())) found.insert(it->path().lexically_normal());
        if (ec) return fail("\"", entry, "\": cannot list ", path.string(), ": ", ec.message());
        if (found.size() == before) return fail("\"", entry, "\": folder holds no .gltf or .glb file");
      } else if (std::filesystem::is_regular_file(path, ec)) {
        found.insert(path);
      } else {
        return fail("\"", entry, "\": no such file or folder (", path.string(), ")");
      }
      continue;
    }
    // Walk from the longest leading part without wildcards.
    const std::string generic = path.generic_string();
    std::size_t wildcard = generic.find_first_of("*?[");
    std::size_t slash = generic.rfind('/', wildcard);
    std::filesystem::path root = slash == std::string::npos ? std::filesystem::path(".")
                                                            : std::filesystem::path(generic.substr(0, slash + 1));
    if (std::filesystem::is_directory(root, ec)) {
      for (auto it = std::filesystem::recursive_directory_iterator(root, kWalk, ec);
           !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
        if (!it->is_regular_file(ec)) continue;
        std::filesystem::path candidate = it->path().lexically_normal();
        if (glob_match(generic, candidate.generic_string())) found.insert(candidate);
      }
      if (ec) return fail("\"", entry, "\": cannot list ", root.string(), ": ", ec.message());
    }
    if (found.size() == before) return fail("\"", entry, "\": no file matches");
  }
  return std::vector<std::filesystem::path>(found.begin(), found.end());
}

Result<std::filesystem::path> output_path(std::string_view tpl, const std::filesystem::path& input) {
  std::string out;
  for (std::size_t i = 0; i < tpl.size(); ++i) {
    if (tpl[i] != '{') {
      out.push_back(tpl[i]);
      continue;
    }
    std::size_t close = tpl.find('}', i);
    if (close == std::string_view::npos) return fail("output \"", tpl, "\": unclosed '{'");
    std::string_view key = tpl.substr(i + 1, close - i - 1);
    if (key == "stem") out += input.stem().string();
    else if (key == "name") out += input.filename().string();
    else if (key == "ext") out += input.extension().string().substr(input.has_extension() ? 1 : 0);
    else if (key == "dir") out += input.parent_path().string();
    else return fail("output \"", tpl, "\": unknown placeholder {", key, "} (use {stem}, {name}, {ext}, {dir})");
    i = close;
  }
  return std::filesystem::path(out);
}

std::vector<std::filesystem::path> shard(std::span<const std::filesystem::path> inputs, int index, int count) {
  std::vector<std::filesystem::path> out;
  for (std::size_t i = static_cast<std::size_t>(index); i < inputs.size(); i += static_cast<std::size_t>(count))
    out.push_back(inputs[i]);
  return out;
}

Result<ShardSpec> parse_shard(std::string_view text) {
  ShardSpec s;
  std::size_t slash = text.find('/');
  auto number = [](std::string_view t, int& v) {  // read as every typed number is (option_reader.h)
    auto r = read_number(t, true, {.doc = "", .min = 0});
    if (r) v = static_cast<int>(*r);
    return r.has_value();
  };
  if (slash == std::string_view::npos || !number(text.substr(0, slash), s.index) ||
      !number(text.substr(slash + 1), s.count) || s.count < 1 || s.index < 0 || s.index >= s.count)
    return fail("--shard ", text, ": expected I/N with 0 <= I < N (e.g. 0/4 ... 3/4)");
  return s;
}

}  // namespace skelpipe
