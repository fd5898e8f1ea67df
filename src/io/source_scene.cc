// The scene as read (io/source_scene.h): the scene building of read_gltf() again, on the kept
// document, without touching it.
#include "skelpipe/io/source_scene.h"

#include "io/scene_build.h"

namespace skelpipe::io {

Result<Scene> source_scene(const Asset& asset) {
  if (!asset.source) return asset.scene;
  const SourceDocument& doc = *asset.source;
  Scene scene;
  std::vector<std::string> warnings;  // said when the file was read
  std::vector<AnimationOrigin> origins;
  Status s = read_nodes(doc.model, scene, warnings);
  if (s) s = read_skins(doc, scene);
  if (s) s = read_animations(doc.json, doc, scene, origins, warnings);
  if (!s) return s.error().at(asset.path.string());
  return scene;
}

}  // namespace skelpipe::io
