// The tinygltf hand-off: the one place a glTF document is parsed by tinygltf (contract:
// io/tinygltf_load.h).
#include "io/tinygltf_load.h"

#include <cstring>
#include <optional>
#include <utility>

namespace skelpipe::io {

using nlohmann::json;

namespace {

// tinygltf would decode every image; skelpipe passes images through by URI or bufferView.
bool keep_image_undecoded(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                          const unsigned char*, int, void*) {
  return true;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (char& ch : s)
    if (ch == '\n') ch = ';';
  return s;
}

// True when buffers[i] has no data: no uri, and not the GLB BIN chunk (buffers[0] of a GLB).
bool is_unknown_buffer(const json& doc, const Container& c, std::size_t i) {
  auto buffers = doc.find("buffers");
  if (buffers == doc.end() || !buffers->is_array() || i >= buffers->size()) return false;
  const json& b = (*buffers)[i];
  return b.is_object() && !b.contains("uri") && !(c.binary && i == 0);
}

}  // namespace

std::vector<std::size_t> unknown_buffers(const json& doc, const Container& c) {
  std::vector<std::size_t> out;
  if (auto buffers = doc.find("buffers"); buffers != doc.end() && buffers->is_array())
    for (std::size_t i = 0; i < buffers->size(); ++i)
      if (is_unknown_buffer(doc, c, i)) out.push_back(i);
  return out;
}

bool bin_chunk_is_buffer0(const json& doc, const Container& c) {
  if (!c.binary || !c.has_bin) return false;
  auto buffers = doc.find("buffers");
  return buffers != doc.end() && buffers->is_array() && !buffers->empty() &&
         (*buffers)[0].is_object() && !(*buffers)[0].contains("uri");
}

namespace {

void append_u32(std::string& out, std::uint32_t v) {
  char b[4];
  std::memcpy(b, &v, 4);  // little-endian, as GLB
  out.append(b, 4);
}

// The JSON tinygltf is handed in place of the file's, when it differs: buffers[0] 4 bytes long when
// the GLB BIN chunk is read in place (`bin_in_place`), and each buffer of `unknown` (no data) a
// 4-byte data URI, which tinygltf can load (it refuses a .gltf buffer without uri). `doc` is the
// parsed JSON; it is changed only for the moment of writing the stand-in's text.
std::string stand_in_json(json& doc, bool bin_in_place, const std::vector<std::size_t>& unknown,
                          const std::vector<std::size_t>& unusable, bool drop_images) {
  // An accessor tinygltf would refuse for its type (unknown_type.gltf) is a SCALAR FLOAT to it.
  std::vector<json> kept_accessors;
  kept_accessors.reserve(unusable.size());
  for (std::size_t i : unusable) {
    json& a = doc["accessors"][i];
    kept_accessors.push_back(a);
    a["type"] = "SCALAR";
    a["componentType"] = TINYGLTF_COMPONENT_TYPE_FLOAT;
    if (auto sp = a.find("sparse"); sp != a.end() && sp->is_object() && sp->contains("indices") &&
                                    (*sp)["indices"].is_object())
      (*sp)["indices"]["componentType"] = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    a.erase("min");
    a.erase("max");
  }
  std::optional<json> declared;
  if (bin_in_place) declared = std::exchange(doc["buffers"][0]["byteLength"], 4);
  std::vector<json> kept;
  kept.reserve(unknown.size());
  for (std::size_t i : unknown)
    kept.push_back(std::exchange(doc["buffers"][i],
                                 json{{"byteLength", 4}, {"uri", "data:application/octet-stream;base64,AAAAAA=="}}));
  json images;
  if (auto it = doc.find("images"); drop_images && it != doc.end()) {
    images = std::move(*it);
    doc.erase(it);
  }
  // The parser accepted only valid UTF-8, so `replace` never replaces anything here.
  std::string text = doc.dump(-1, ' ', false, json::error_handler_t::replace);
  if (declared) doc["buffers"][0]["byteLength"] = std::move(*declared);
  for (std::size_t k = 0; k < unknown.size(); ++k) doc["buffers"][unknown[k]] = std::move(kept[k]);
  for (std::size_t k = 0; k < unusable.size(); ++k) doc["accessors"][unusable[k]] = std::move(kept_accessors[k]);
  if (!images.is_null()) doc["images"] = std::move(images);
  return text;
}

// tinygltf copies a GLB's BIN chunk into its own buffer (a zero-fill, then a memcpy: two passes
// over as much fresh memory as the file). It is handed a stand-in instead: the JSON of
// stand_in_json() and a 4-byte BIN chunk; the reader decodes the real chunk in place. The stand-in
// has no images either: tinygltf would hand its image loader a pointer into buffer 0 at each
// image's bufferView, past the stand-in's 4 bytes (skelpipe passes images through from the
// document's own JSON and never reads tinygltf's). `doc` is the parsed JSON (checked: buffers[0]
// fits in the chunk).
std::string stand_in_glb(json& doc, bool bin_in_place, const std::vector<std::size_t>& unknown,
                         const std::vector<std::size_t>& unusable) {
  std::string text = stand_in_json(doc, bin_in_place, unknown, unusable, true);
  text.append((4 - text.size() % 4) % 4, ' ');
  std::string glb;
  glb.reserve(12 + 8 + text.size() + 8 + 4);
  append_u32(glb, kGlbMagic);
  append_u32(glb, 2);
  append_u32(glb, static_cast<std::uint32_t>(12 + 8 + text.size() + 8 + 4));
  append_u32(glb, static_cast<std::uint32_t>(text.size()));
  append_u32(glb, kChunkJson);
  glb += text;
  append_u32(glb, 4);
  append_u32(glb, kChunkBin);
  append_u32(glb, 0);
  return glb;
}

}  // namespace

Result<tinygltf::Model> load_model(const Container& c, json& doc,
                                   bool bin_in_place, bool stand_in,
                                   const std::vector<std::size_t>& unknown,
                                   const std::vector<std::size_t>& unusable,
                                   const std::filesystem::path& base_dir,
                                   std::vector<std::string>& warnings) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keep_image_undecoded, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  bool ok = false;
  if (!c.binary && stand_in) {
    const std::string text = stand_in_json(doc, false, unknown, unusable, false);
    ok = loader.LoadASCIIFromString(&model, &err, &warn, text.data(), static_cast<unsigned>(text.size()),
                                    base_dir.string());
  } else if (stand_in) {
    const std::string glb = stand_in_glb(doc, bin_in_place, unknown, unusable);
    ok = loader.LoadBinaryFromMemory(&model, &err, &warn,
                                     reinterpret_cast<const unsigned char*>(glb.data()),
                                     static_cast<unsigned>(glb.size()), base_dir.string());
  } else {
    // A GLB whose buffers all have a uri (no BIN chunk read in place): tinygltf gets its JSON chunk
    // as text, never the container, which glb_container.h has checked already and tinygltf would
    // refuse for a chunk of unknown type, which the spec says to skip.
    ok = loader.LoadASCIIFromString(&model, &err, &warn, c.json_text.data(),
                                    static_cast<unsigned>(c.json_text.size()), base_dir.string());
  }
  if (!warn.empty()) warnings.push_back("tinygltf: " + trim(warn));
  if (!ok) return fail(trim(err.empty() ? std::string("could not be parsed as glTF") : err));
  return model;
}

}  // namespace skelpipe::io
