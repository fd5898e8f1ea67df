#include "io/glb_container.h"

#include <cstdio>
#include <cstring>
#include <string>

namespace skelpipe::io {
namespace {

constexpr std::uint64_t kHeaderBytes = 12;
constexpr std::uint64_t kChunkHeaderBytes = 8;

std::uint32_t read_u32(std::span<const unsigned char> bytes, std::uint64_t at) {
  std::uint32_t v;
  std::memcpy(&v, bytes.data() + at, 4);
  return v;  // glTF is little-endian, as is every machine skelpipe targets
}

std::string type_name(std::uint32_t type) {
  if (type == kChunkJson) return "JSON";
  if (type == kChunkBin) return "BIN";
  char hex[24];
  std::snprintf(hex, sizeof hex, "type 0x%08x", type);
  return hex;
}

}  // namespace

Result<Container> parse_container(std::span<const unsigned char> bytes, bool named_glb) {
  Container c;
  const std::uint64_t size = bytes.size();
  c.binary = named_glb || (size >= 4 && read_u32(bytes, 0) == kGlbMagic);
  if (!c.binary) {
    c.json_text = std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    return c;
  }
  if (size < kHeaderBytes)
    return fail("GLB header: the file ends after ", size, " of its 12 bytes")
        .with_code("GLB_UNEXPECTED_END_OF_HEADER");
  if (const std::uint32_t magic = read_u32(bytes, 0); magic != kGlbMagic) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%08x", magic);
    return fail("GLB header: magic ", hex, ", expected 0x46546c67 (\"glTF\")").with_code("GLB_INVALID_MAGIC");
  }
  if (const std::uint32_t version = read_u32(bytes, 4); version != 2)
    return fail("GLB header: version ", version, ", expected 2").with_code("GLB_INVALID_VERSION");
  const std::uint64_t length = read_u32(bytes, 8);
  if (length <= kHeaderBytes)
    return fail("GLB header: declared length ", length, " leaves no room for a chunk")
        .with_code("GLB_LENGTH_TOO_SMALL");

  bool has_json = false;
  std::uint64_t at = kHeaderBytes;
  // Chunks are read as a stream, as the Khronos validator reads them: a chunk header is read
  // wherever the file has one, then checked against the declared length.
  for (std::size_t index = 0; at < length; ++index) {
    if (at == size)
      return fail("GLB header: declares ", length, " bytes, the file has ", size)
          .with_code("GLB_LENGTH_MISMATCH");
    const std::string chunk = "GLB chunk " + std::to_string(index);
    if (size - at < kChunkHeaderBytes)
      return fail(chunk, ": the file ends inside its 8-byte header (at byte ", size, ")")
          .with_code("GLB_UNEXPECTED_END_OF_CHUNK_HEADER");
    const std::uint64_t chunk_length = read_u32(bytes, at);
    const std::uint32_t type = read_u32(bytes, at + 4);
    const std::string named = chunk + " (" + type_name(type) + ")";
    const std::uint64_t data = at + kChunkHeaderBytes, end = data + chunk_length;
    // Section 4.4.3: "the start and the end of each chunk must be aligned to a 4-byte boundary".
    if (chunk_length % 4 != 0)
      return fail(named, ": length ", chunk_length, " is not a multiple of 4")
          .with_code("GLB_CHUNK_LENGTH_UNALIGNED");
    if (end > length)
      return fail(named, ": length ", chunk_length, " at byte ", at, " runs past the declared end of the GLB (",
                  length, " bytes)")
          .with_code("GLB_CHUNK_TOO_BIG");
    if (index == 0 && type != kChunkJson)
      return fail(named, ": the first chunk must be JSON").with_code("GLB_UNEXPECTED_FIRST_CHUNK");
    if (type == kChunkJson && chunk_length == 0) return fail(named, ": empty").with_code("GLB_EMPTY_CHUNK");
    if ((type == kChunkJson && has_json) || (type == kChunkBin && c.has_bin))
      return fail(named, ": a second ", type_name(type), " chunk (a GLB has at most one)")
          .with_code("GLB_DUPLICATE_CHUNK");
    if (type == kChunkBin && index != 1)
      return fail(named, ": the BIN chunk must be the second chunk").with_code("GLB_UNEXPECTED_BIN_CHUNK");
    if (end > size)
      return fail(named, ": the file ends inside its data (", chunk_length, " bytes from byte ", data,
                  ", the file has ", size, ")")
          .with_code("GLB_UNEXPECTED_END_OF_CHUNK_DATA");
    if (type == kChunkJson) {
      has_json = true;
      c.json_text = std::string_view(reinterpret_cast<const char*>(bytes.data() + data), chunk_length);
    } else if (type == kChunkBin) {
      c.has_bin = true;
      c.bin_size = chunk_length;
      c.bin = bytes.data() + data;
    }
    at = end;
  }
  c.extra_bytes = size - length;
  return c;
}

}  // namespace skelpipe::io
