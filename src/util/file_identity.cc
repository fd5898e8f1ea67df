#include "skelpipe/util/file_identity.h"

#include <map>

#include <sys/stat.h>

namespace skelpipe {

std::string file_identity(const std::filesystem::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0)  // follows symlinks: a link is the file it points to
    return "inode:" + std::to_string(static_cast<unsigned long long>(st.st_dev)) + ":" +
           std::to_string(static_cast<unsigned long long>(st.st_ino));
  std::error_code ec;
  std::filesystem::path absolute = std::filesystem::absolute(path, ec);
  if (ec) absolute = path;
  std::filesystem::path canonical = std::filesystem::weakly_canonical(absolute, ec);
  return "path:" + (ec ? absolute.lexically_normal() : canonical).generic_string();
}

bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
  return file_identity(a) == file_identity(b);
}

std::optional<std::string> find_write_clash(std::span<const NamedFile> reads,
                                            std::span<const NamedFile> writes) {
  std::map<std::string, const NamedFile*> read_by_id, written_by_id;
  for (const NamedFile& r : reads) read_by_id.emplace(file_identity(r.path), &r);
  auto describe = [](const NamedFile& f) { return f.path.string() + " (" + f.role + ")"; };
  for (const NamedFile& w : writes) {
    const std::string id = file_identity(w.path);
    if (auto it = read_by_id.find(id); it != read_by_id.end())
      return describe(w) + " would replace " + describe(*it->second) +
             "; skelpipe never replaces a file it reads";
    auto [it, inserted] = written_by_id.emplace(id, &w);
    if (!inserted)
      return describe(w) + " would replace " + describe(*it->second) +
             ", which the same run writes";
  }
  return std::nullopt;
}

}  // namespace skelpipe
