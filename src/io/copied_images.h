// Where a .gltf output's external images go (private to io/; the naming rule is stated in
// include/skelpipe/io/asset_files.h).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace skelpipe::io {

struct CopiedImage {
  std::filesystem::path source;       // the source file (URI resolved against the source's folder)
  std::filesystem::path destination;  // beside the output
  std::vector<std::size_t> images;    // indices of the images that use it
};

// The image files a write of `doc` (read from `source_path`) to `out` copies: none for a .glb
// (it embeds them) or a document without external images.
std::vector<CopiedImage> copied_images(const nlohmann::json& doc, const std::filesystem::path& source_path,
                                       const std::filesystem::path& out);

// Whether `out` names a .glb (by extension, any case).
bool is_glb_path(const std::filesystem::path& out);

}  // namespace skelpipe::io
