#include "skelpipe/pipeline/inputs.h"

#include <algorithm>
#include <charconv>
#include <map>
#include <tuple>

#include "skelpipe/stages/option_reader.h"
#include "skelpipe/util/file_template.h"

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

// The files found so far, keyed by identity (the canonical path: one file however spelled).
class Found {
 public:
  void add(const std::filesystem::path& path, const std::filesystem::path& base) {
    std::error_code ec;
    std::filesystem::path key = std::filesystem::weakly_canonical(path, ec);
    if (ec) key = std::filesystem::absolute(path).lexically_normal();
    auto [it, inserted] = files_.emplace(key, InputFile{path, base});
    // The outermost base wins (an ancestor has fewer components), whichever entry came first;
    // between equally deep ones (a file reached through a symlink), the first in sort order.
    auto rank = [](const InputFile& f) {
      return std::tuple(std::distance(f.base.begin(), f.base.end()), f.base, f.path);
    };
    if (!inserted && rank(InputFile{path, base}) < rank(it->second)) it->second = InputFile{path, base};
  }
  std::vector<InputFile> sorted() const {
    std::vector<InputFile> out;
    for (const auto& [key, file] : files_) out.push_back(file);
    std::sort(out.begin(), out.end(), [](const InputFile& a, const InputFile& b) { return a.path < b.path; });
    return out;
  }

 private:
  std::map<std::filesystem::path, InputFile> files_;
};

}  // namespace

Result<std::vector<InputFile>> expand_inputs(std::span<const std::string> entries,
                                             const std::filesystem::path& base) {
  Found found;
  for (const std::string& entry : entries) {
    std::filesystem::path path(entry);
    if (path.is_relative()) path = base / path;
    path = path.lexically_normal();
    std::error_code ec;
    if (!has_glob(entry) || std::filesystem::is_regular_file(path, ec)) {  // a file named "a[1].glb" is a file
      if (std::filesystem::is_directory(path, ec)) {
        const std::filesystem::path folder = path.has_filename() ? path : path.parent_path();
        std::size_t matches = 0;
        for (auto it = std::filesystem::recursive_directory_iterator(folder, kWalk, ec);
             !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec))
          if (it->is_regular_file(ec) && is_gltf(it->path())) {
            found.add(it->path().lexically_normal(), folder);
            ++matches;
          }
        if (ec) return fail("\"", entry, "\": cannot list ", path.string(), ": ", ec.message());
        if (matches == 0) return fail("\"", entry, "\": folder holds no .gltf or .glb file");
      } else if (std::filesystem::is_regular_file(path, ec)) {
        // A bare name ("walk.glb", from a pipeline in the working directory) has the folder "."
        // as its base, not the empty path, which std::filesystem::absolute() refuses.
        found.add(path, path.has_parent_path() ? path.parent_path() : std::filesystem::path("."));
      } else {
        return fail("\"", entry, "\": no such file or folder (", path.string(), ")");
      }
      continue;
    }
    // Walk from the longest leading part without wildcards: the glob's fixed prefix, its base.
    const std::string generic = path.generic_string();
    std::size_t wildcard = generic.find_first_of("*?[");
    std::size_t slash = generic.rfind('/', wildcard);
    std::filesystem::path root = slash == std::string::npos ? std::filesystem::path(".")
                                                            : std::filesystem::path(generic.substr(0, slash + 1));
    std::size_t matches = 0, others = 0;
    if (std::filesystem::is_directory(root, ec)) {
      const std::filesystem::path folder = root.has_filename() ? root : root.parent_path();
      for (auto it = std::filesystem::recursive_directory_iterator(root, kWalk, ec);
           !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
        if (!it->is_regular_file(ec)) continue;
        std::filesystem::path candidate = it->path().lexically_normal();
        if (!glob_match(generic, candidate.generic_string())) continue;
        if (!is_gltf(candidate)) {
          ++others;
          continue;
        }
        found.add(candidate, folder);
        ++matches;
      }
      if (ec) return fail("\"", entry, "\": cannot list ", root.string(), ": ", ec.message());
    }
    if (matches == 0 && others > 0)
      return fail("\"", entry, "\": matches no .gltf or .glb file (only ", others, " other file",
                  others == 1 ? "" : "s", ")");
    if (matches == 0) return fail("\"", entry, "\": no file matches");
  }
  return found.sorted();
}

std::vector<std::filesystem::path> input_paths(std::span<const InputFile> inputs) {
  std::vector<std::filesystem::path> out;
  for (const InputFile& f : inputs) out.push_back(f.path);
  return out;
}

Result<std::filesystem::path> output_path(std::string_view tpl, const std::filesystem::path& input,
                                          const std::filesystem::path& base) {
  auto out = fill_file_template(tpl, input, base);
  if (!out) return out.error().at("output");
  return out;
}

Status check_output_extension(std::string_view tpl, std::string_view what) {
  auto ends_with = [tpl](std::string_view end) {
    return tpl.size() >= end.size() && tpl.substr(tpl.size() - end.size()) == end;
  };
  if (ends_with(".glb") || ends_with(".gltf") || ends_with(".{ext}")) return Status::ok();
  return fail(what, " must end in .glb or .gltf (or .{ext}: the input's own), got \"", tpl, "\"");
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
