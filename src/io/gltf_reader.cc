// read_gltf(), the map of the reading; each step is a piece of io/ with its own private header:
//   open_document()  phase 1, the SourceDocument
//     file bytes                   io/file_bytes.h      read_file_bytes()
//     GLB container                io/glb_container.h   parse_container()
//     JSON text                    io/json_text.h       parse_json()
//     JSON pre-checks              io/json_prechecks.h  integral_floats_to_integers() ...
//                                                       check_tinygltf_requirements()
//     tinygltf hand-off            io/tinygltf_load.h   load_model()
//     buffers, accessor bounds     io/accessor.h        check_accessor_bounds()
//   build_asset()    phase 2, the Scene
//     scene building               io/scene_build.h     read_nodes(), read_skins(), read_animations()
// After reading: as-read detection (io/as_read.h, for the writer) and the public queries on an
// Asset (gltf_reader_queries.cc).
#include "skelpipe/io/gltf_reader.h"

#include <algorithm>
#include <memory>
#include <span>
#include <utility>

#include "io/accessor.h"
#include "io/copied_images.h"
#include "io/file_bytes.h"
#include "io/glb_container.h"
#include "io/json_prechecks.h"
#include "io/json_text.h"
#include "io/scene_build.h"
#include "io/source_document.h"
#include "io/tinygltf_load.h"

namespace skelpipe::io {

Result<Asset> read_gltf(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::vector<std::string> warnings;
  auto source = open_document(path, warnings);
  if (!source) return source.error().at(file);
  auto asset = build_asset(std::move(*source), std::move(warnings));
  if (!asset) return asset.error().at(file);
  return asset;
}

Result<std::shared_ptr<SourceDocument>> open_document(const std::filesystem::path& path,
                                                      std::vector<std::string>& warnings,
                                                      DocumentIssues* issues) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return bytes.error().with_code("FILE_UNREADABLE");
  auto container = parse_container((*bytes)->bytes(), is_glb_path(path));
  if (!container) return container.error();
  if (container->extra_bytes > 0)
    warnings.push_back("GLB: " + std::to_string(container->extra_bytes) +
                       (container->extra_bytes == 1 ? " byte" : " bytes") +
                       " after the length the header declares, ignored");
  auto doc = parse_json(container->json_text);
  if (!doc) return doc.error();
  const std::filesystem::path base_dir = path.parent_path();
  const bool renumbered = integral_floats_to_integers(*doc);
  if (Status s = check_document_shape(*doc); !s) return s.error();  // its own codes
  DocumentIssues found;
  std::vector<std::size_t> unusable;
  check_schema(*doc, found);  // the other checks assume the schema's types
  if (found.empty())
    check_views_and_accessors(*doc, check_buffers(*doc, *container, base_dir, found), found, unusable);
  if (issues) issues->insert(issues->end(), found.begin(), found.end());
  auto blocking = std::find_if(found.begin(), found.end(), [](const DocumentIssue& i) { return i.blocking; });
  if (blocking != found.end())
    return fail(blocking->path, ": ", blocking->message).with_code(blocking->code);
  for (const DocumentIssue& i : found) warnings.push_back(i.path + ": " + i.message);
  if (Status s = check_tinygltf_requirements(*doc); !s) return s.error();  // its own codes

  auto source = std::make_shared<SourceDocument>();
  source->path = path;
  source->binary = container->binary;
  const bool bin_in_place = bin_chunk_is_buffer0(*doc, *container);
  const std::vector<std::size_t> unknown = unknown_buffers(*doc, *container);
  auto model = load_model(*container, *doc, bin_in_place,
                          bin_in_place || renumbered || !unknown.empty() || !unusable.empty(), unknown,
                          unusable, base_dir, warnings);
  if (!model) return model.error().with_code("GLTF_INVALID");
  source->model = std::move(*model);
  source->json = std::move(*doc);
  source->buffers.reserve(source->model.buffers.size());
  for (const tinygltf::Buffer& b : source->model.buffers)
    source->buffers.emplace_back(b.data.data(), b.data.size());
  if (bin_in_place && !source->buffers.empty()) {
    // check_buffers() made sure that the declared length fits in the chunk.
    const auto declared = source->json["buffers"][0]["byteLength"].get<std::uint64_t>();
    source->buffers[0] = std::span<const unsigned char>(container->bin, declared);
    source->model.buffers[0].data.clear();  // the stand-in's 4 bytes: nothing to read there
    source->file = std::move(*bytes);
  }
  source->accessor_unusable.assign(source->model.accessors.size(), 0);
  for (std::size_t i : unusable) source->accessor_unusable[i] = 1;
  source->buffer_known.assign(source->buffers.size(), 1);
  source->buffer_lengths.resize(source->buffers.size());
  for (std::size_t i = 0; i < source->buffers.size(); ++i)
    source->buffer_lengths[i] = source->buffers[i].size();
  for (std::size_t i : unknown) {  // the stand-in's 4 bytes are not the buffer's
    source->buffers[i] = {};
    source->model.buffers[i].data.clear();
    source->buffer_known[i] = 0;
    source->buffer_lengths[i] = source->json["buffers"][i]["byteLength"].get<std::uint64_t>();
  }
  for (std::size_t i = 0; i < source->model.accessors.size(); ++i)
    if (Status s = check_accessor_bounds(*source, static_cast<int>(i)); !s)
      return s.error().with_code("GLTF_INVALID");
  return source;
}

Result<Asset> build_asset(std::shared_ptr<SourceDocument> source, std::vector<std::string> warnings) {
  Asset asset;
  asset.path = source->path;
  asset.warnings = std::move(warnings);
  if (Status s = read_nodes(source->model, asset.scene, asset.warnings); !s) return s.error();
  if (Status s = read_skins(*source, asset.scene); !s) return s.error();
  if (Status s = read_animations(source->json, *source, asset.scene, source->animations,
                                 asset.warnings); !s)
    return s.error();
  source->nodes = asset.scene.nodes;
  source->skins = asset.scene.skins;
  asset.source = std::move(source);
  return asset;
}

}  // namespace skelpipe::io
