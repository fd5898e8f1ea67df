// glTF documents built in tests: the JSON plus the bytes of one buffer, written as a .gltf (the
// buffer as a data: URI) or a .glb (the buffer as the BIN chunk). Tests break one thing in a valid
// document, so everything here stays editable: `doc` is plain JSON and every accessor's bytes can
// be overwritten in place.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace skelpipe::testing {

inline void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::string base64(const std::vector<unsigned char>& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    out += {kAlphabet[(v >> 18) & 63], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63],
            kAlphabet[v & 63]};
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = bytes[i] << 16;
    out += {kAlphabet[(v >> 18) & 63], kAlphabet[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (bytes[i] << 16) | (bytes[i + 1] << 8);
    out += {kAlphabet[(v >> 18) & 63], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63], '='};
  }
  return out;
}

// `doc` with buffers[0].uri set to the data: URI of `bin`, unless the test gave it a uri.
inline nlohmann::json with_data_uri(nlohmann::json doc, const std::vector<unsigned char>& bin) {
  if (doc.contains("buffers") && !doc["buffers"][0].contains("uri"))
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(bin);
  return doc;
}

// A GLB 2.0 file (glTF 2.0 section 4.4): `doc` as the JSON chunk (buffers[0] loses its uri and
// becomes the GLB-stored buffer) and `bin` as the BIN chunk.
inline std::string glb_bytes(nlohmann::json doc, const std::vector<unsigned char>& bin) {
  if (doc.contains("buffers")) doc["buffers"][0].erase("uri");
  std::string text = doc.dump();
  while (text.size() % 4) text.push_back(' ');
  std::vector<unsigned char> padded = bin;
  while (padded.size() % 4) padded.push_back(0);
  std::string out;
  auto put = [&out](std::uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  put(0x46546C67);  // "glTF"
  put(2);
  put(static_cast<std::uint32_t>(12 + 8 + text.size() + 8 + padded.size()));
  put(static_cast<std::uint32_t>(text.size()));
  put(0x4E4F534A);  // "JSON"
  out += text;
  put(static_cast<std::uint32_t>(padded.size()));
  put(0x004E4942);  // "BIN\0"
  out.append(reinterpret_cast<const char*>(padded.data()), padded.size());
  return out;
}

// Builds a document whose accessors each have a bufferView of their own in buffers[0].
class GltfBuilder {
 public:
  nlohmann::json doc = {{"asset", {{"version", "2.0"}}}};

  // A FLOAT accessor of `type` ("SCALAR", "VEC3", "MAT4"...) holding `values`; returns its index.
  int add_floats(const std::vector<float>& values, const std::string& type) {
    const std::size_t at = append(values.data(), values.size() * 4);
    return add_accessor(at, values.size() * 4, 5126, values.size() / components(type), type, false);
  }

  // An integer accessor (5120 BYTE ... 5125 UNSIGNED_INT) holding `values`; returns its index.
  int add_integers(const std::vector<std::int64_t>& values, int component_type,
                   const std::string& type, bool normalized = false) {
    const std::size_t size = component_size(component_type);
    std::vector<unsigned char> bytes(values.size() * size);
    for (std::size_t i = 0; i < values.size(); ++i) put(bytes.data() + i * size, component_type, values[i]);
    const std::size_t at = append(bytes.data(), bytes.size());
    return add_accessor(at, bytes.size(), component_type, values.size() / components(type), type,
                        normalized);
  }

  // Overwrites component `i` (counting all components of all elements, tightly packed) of
  // accessor `accessor` with `value`, in the accessor's own component type.
  void set(int accessor, std::size_t i, double value) {
    const nlohmann::json& a = doc["accessors"][static_cast<std::size_t>(accessor)];
    const nlohmann::json& view = doc["bufferViews"][a["bufferView"].get<std::size_t>()];
    const int type = a["componentType"];
    const std::size_t offset = view["byteOffset"].get<std::size_t>() +
                               a.value("byteOffset", std::size_t{0}) + i * component_size(type);
    if (type == 5126) {
      const auto f = static_cast<float>(value);
      std::memcpy(bin_.data() + offset, &f, 4);
    } else {
      put(bin_.data() + offset, type, static_cast<std::int64_t>(value));
    }
  }

  const std::vector<unsigned char>& bin() const { return bin_; }
  nlohmann::json finished() const { return with_data_uri(doc, bin_); }

  // Writes the document to `file`: a .glb when the name says so, else a .gltf with a data: URI.
  std::filesystem::path write(const std::filesystem::path& file) const {
    write_bytes(file, file.extension() == ".glb" ? glb_bytes(doc, bin_) : finished().dump());
    return file;
  }

 private:
  static std::size_t components(const std::string& type) {
    if (type == "SCALAR") return 1;
    if (type == "VEC2") return 2;
    if (type == "VEC3") return 3;
    if (type == "VEC4" || type == "MAT2") return 4;
    if (type == "MAT3") return 9;
    return 16;  // MAT4
  }
  static std::size_t component_size(int component_type) {
    return component_type == 5120 || component_type == 5121   ? 1
           : component_type == 5122 || component_type == 5123 ? 2
                                                               : 4;
  }
  static void put(unsigned char* p, int component_type, std::int64_t v) {
    switch (component_type) {
      case 5120: case 5121: *p = static_cast<unsigned char>(v); break;
      case 5122: case 5123: {
        const auto u = static_cast<std::uint16_t>(v);
        std::memcpy(p, &u, 2);
        break;
      }
      default: {
        const auto u = static_cast<std::uint32_t>(v);
        std::memcpy(p, &u, 4);
      }
    }
  }
  // Appends `size` bytes at the next 4-byte boundary (glTF 2.0 3.6.2.4 alignment); returns where.
  std::size_t append(const void* data, std::size_t size) {
    while (bin_.size() % 4) bin_.push_back(0);
    const std::size_t at = bin_.size();
    bin_.resize(at + size);
    if (size > 0) std::memcpy(bin_.data() + at, data, size);
    doc["buffers"] = {{{"byteLength", bin_.size()}}};
    return at;
  }
  int add_accessor(std::size_t offset, std::size_t length, int component_type, std::size_t count,
                   const std::string& type, bool normalized) {
    doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}});
    nlohmann::json a = {{"bufferView", doc["bufferViews"].size() - 1},
                        {"componentType", component_type},
                        {"count", count},
                        {"type", type}};
    if (normalized) a["normalized"] = true;
    doc["accessors"].push_back(std::move(a));
    return static_cast<int>(doc["accessors"].size() - 1);
  }

  std::vector<unsigned char> bin_;
};

}  // namespace skelpipe::testing
