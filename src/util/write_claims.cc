#include "skelpipe/util/write_claims.h"

#include <array>

namespace skelpipe {
namespace {

// file_identity() changes when the file comes into being (its path, then its
// inode), and a claimed file is written before the next job claims it: every
// file is also keyed by its path, with the symlinks of its existing part
// resolved.
std::array<std::string, 2> keys_of(const std::filesystem::path& file) {
  std::error_code ec;
  std::filesystem::path path = std::filesystem::weakly_canonical(std::filesystem::absolute(file, ec), ec);
  if (ec) path = std::filesystem::absolute(file, ec).lexically_normal();
  return {file_identity(file), "path:" + path.string()};
}

}  // namespace

WriteClaims::WriteClaims(std::span<const NamedFile> reserved) {
  for (const NamedFile& f : reserved)
    for (std::string& key : keys_of(f.path)) owners_.emplace(std::move(key), Owner{{}, f});
}

Status WriteClaims::claim(const std::filesystem::path& input, std::span<const NamedFile> files) {
  std::vector<std::array<std::string, 2>> keys;
  keys.reserve(files.size());
  for (const NamedFile& f : files) keys.push_back(keys_of(f.path));
  const std::string by = input.string();
  std::lock_guard lock(mutex_);
  for (std::size_t i = 0; i < files.size(); ++i)
    for (const std::string& key : keys[i]) {
      auto it = owners_.find(key);
      if (it == owners_.end() || (!it->second.input.empty() && it->second.input == by)) continue;
      const Owner& o = it->second;
      if (o.input.empty())
        return fail(files[i].path.string(), " (", files[i].role, " of input ", by, ") would replace ",
                    o.file.path.string(), " (", o.file.role, ")");
      return fail(files[i].path.string(), " (", files[i].role, " of input ", by, ") is also written by input ", o.input,
                  " (", o.file.role, "): the inputs of a batch may not share a file");
    }
  for (std::size_t i = 0; i < files.size(); ++i)
    for (const std::string& key : keys[i]) owners_.emplace(key, Owner{by, files[i]});
  return Status::ok();
}

}  // namespace skelpipe
