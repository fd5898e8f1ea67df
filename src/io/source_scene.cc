// The scene as read (io/source_scene.h).
#include "skelpipe/io/source_scene.h"

#include "io/source_document.h"

namespace skelpipe::io {

Result<Scene> source_scene(const Asset& asset) {
  if (!asset.source) return asset.scene;
  auto again = build_asset(std::const_pointer_cast<SourceDocument>(asset.source), {});
  if (!again) return again.error().at(asset.path.string());
  return std::move(again->scene);
}

}  // namespace skelpipe::io
