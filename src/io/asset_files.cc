#include "skelpipe/io/asset_files.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>

#include "io/copied_images.h"
#include "io/file_bytes.h"
#include "io/glb_container.h"
#include "io/json_text.h"
#include "io/source_document.h"
#include "io/uri.h"

namespace skelpipe::io {
namespace {

using nlohmann::json;

// The glTF JSON of the file at `path`: the whole file, or a .glb's JSON chunk, through the same
// container and JSON checks as the reader (so a file is refused here for the reason the reader
// gives). Reads no buffer; the file is mapped, not copied (io/file_bytes.h).
Result<json> read_json_only(const std::filesystem::path& path) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return bytes.error().at(path.string());
  auto container = parse_container((*bytes)->bytes(), is_glb_path(path));
  if (!container) return container.error().at(path.string());
  auto doc = parse_json(container->json_text);
  if (!doc) return doc.error().at(path.string());
  return std::move(*doc);
}

// The external (non-data:) URI of doc[array][i], if it has one.
const std::string* external_uri(const json& item) {
  if (!item.is_object()) return nullptr;
  auto uri = item.find("uri");
  if (uri == item.end() || !uri->is_string() || is_data_uri(uri->get_ref<const std::string&>()))
    return nullptr;
  return &uri->get_ref<const std::string&>();
}

std::vector<NamedFile> parts_of(const json& doc, const std::filesystem::path& path) {
  const std::string of = " of input " + path.string();
  std::vector<NamedFile> parts{{path, "input " + path.string()}};
  for (const char* array : {"buffers", "images"}) {
    auto items = doc.find(array);
    if (items == doc.end() || !items->is_array()) continue;
    for (std::size_t i = 0; i < items->size(); ++i)
      if (const std::string* uri = external_uri((*items)[i]))
        parts.push_back({path.parent_path() / uri_to_path(*uri),
                         std::string(array) + "[" + std::to_string(i) + "]" + of});
  }
  return parts;
}

std::vector<NamedFile> outputs_of(const json* doc, const std::filesystem::path& source_path,
                                  const std::filesystem::path& out) {
  std::vector<NamedFile> files{{out, "output " + out.string()}};
  if (is_glb_path(out)) return files;
  // A .bin is claimed whether or not this write has buffer data: a check that is too careful costs
  // a clearer name, one that is not careful enough costs a file.
  files.push_back({std::filesystem::path(out).replace_extension(".bin"), "the .bin of output " + out.string()});
  if (doc)
    for (const CopiedImage& c : copied_images(*doc, source_path, out))
      files.push_back({c.destination, "copy of images[" + std::to_string(c.images.front()) + "] for output " +
                                          out.string()});
  return files;
}

}  // namespace

bool is_glb_path(const std::filesystem::path& out) {
  std::string ext = out.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".glb";
}

std::vector<CopiedImage> copied_images(const json& doc, const std::filesystem::path& source_path,
                                       const std::filesystem::path& out) {
  std::vector<CopiedImage> copies;
  if (is_glb_path(out)) return copies;
  auto images = doc.find("images");
  if (images == doc.end() || !images->is_array()) return copies;
  std::map<std::string, std::size_t> by_uri;  // source URI -> its entry in `copies`
  for (std::size_t i = 0; i < images->size(); ++i) {
    const std::string* uri = external_uri((*images)[i]);
    if (!uri) continue;
    auto [it, inserted] = by_uri.emplace(*uri, copies.size());
    if (inserted) {
      const std::filesystem::path source = source_path.parent_path() / uri_to_path(*uri);
      std::filesystem::path name = out.stem();
      name += ".image" + std::to_string(i) + source.extension().string();
      copies.push_back({source, out.parent_path() / name, {}});
    }
    copies[it->second].images.push_back(i);
  }
  return copies;
}

std::vector<NamedFile> asset_files(const Asset& asset) {
  if (!asset.source) return {};
  return parts_of(asset.source->json, asset.source->path);
}

Result<std::vector<NamedFile>> referenced_files(const std::filesystem::path& path) {
  auto doc = read_json_only(path);
  if (!doc) return doc.error();
  return parts_of(*doc, path);
}

std::vector<NamedFile> files_read(std::span<const std::filesystem::path> inputs) {
  std::vector<NamedFile> files;
  for (const std::filesystem::path& input : inputs) {
    auto parts = referenced_files(input);
    if (!parts) {
      files.push_back({input, "input " + input.string()});
      continue;
    }
    files.insert(files.end(), parts->begin(), parts->end());
  }
  return files;
}

std::vector<NamedFile> output_files(const Asset& asset, const std::filesystem::path& out) {
  return outputs_of(asset.source ? &asset.source->json : nullptr,
                    asset.source ? asset.source->path : std::filesystem::path(), out);
}

std::vector<NamedFile> planned_output_files(const std::filesystem::path& input,
                                            const std::filesystem::path& out) {
  auto doc = read_json_only(input);
  return outputs_of(doc ? &*doc : nullptr, input, out);
}

Status check_sidecars(std::span<const NamedFile> writes, bool replace_unclaimed) {
  if (writes.size() < 2 || replace_unclaimed) return Status::ok();
  const NamedFile& main = writes.front();
  std::vector<std::string> claimed;  // the parts of the existing main output, if any
  std::error_code ec;
  if (std::filesystem::exists(main.path, ec))
    if (auto parts = referenced_files(main.path))
      for (const NamedFile& p : *parts) claimed.push_back(file_identity(p.path));
  for (const NamedFile& w : writes.subspan(1)) {
    if (!std::filesystem::exists(w.path, ec)) continue;
    if (std::find(claimed.begin(), claimed.end(), file_identity(w.path)) != claimed.end()) continue;
    return fail(w.path.string(), " (", w.role, ") exists and is not a part of a previous ",
                main.path.string(), "; skelpipe replaces only its own earlier outputs: move it away "
                "or choose another output name");
  }
  return Status::ok();
}

Status check_write(const Asset& asset, const std::filesystem::path& out,
                   std::span<const NamedFile> other_reads) {
  std::vector<NamedFile> reads = asset_files(asset);
  reads.insert(reads.end(), other_reads.begin(), other_reads.end());
  const std::vector<NamedFile> writes = output_files(asset, out);
  if (auto clash = find_write_clash(reads, writes)) return fail(*clash);
  return check_sidecars(writes, false);
}

}  // namespace skelpipe::io
