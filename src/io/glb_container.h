// The GLB container (glTF 2.0 section 4.4): a 12-byte header, then chunks. Private to io/; every
// reader of a glTF file (the reader, asset_files) goes through parse_container(), so that every
// verb refuses the same files for the same reason.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "skelpipe/error.h"

namespace skelpipe::io {

constexpr std::uint32_t kGlbMagic = 0x46546C67;   // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr std::uint32_t kChunkBin = 0x004E4942;   // "BIN\0"

// What a file holds: its JSON text (the whole file, or a GLB's JSON chunk, padding included) and,
// for a GLB, its BIN chunk. The views point into the bytes given to parse_container().
struct Container {
  bool binary = false;
  std::string_view json_text;
  std::uint64_t bin_size = 0;          // GLB BIN chunk length, 0 when there is none
  const unsigned char* bin = nullptr;  // the BIN chunk's first byte, in the file's bytes
  bool has_bin = false;
  std::uint64_t extra_bytes = 0;       // bytes after the header's declared length (ignored)
};

// Splits a file's bytes into JSON text and BIN chunk. The bytes are read as GLB when `named_glb`
// (the file's name ends in .glb, any case) or when they start with the GLB magic; anything else
// is JSON text, returned whole (parse_json() checks it).
//
// A GLB must follow section 4.4; the first rule broken is an Error carrying the Khronos
// glTF-Validator's code for it (where the validator reports several codes for one file, the first
// one it meets here):
//   GLB_UNEXPECTED_END_OF_HEADER        fewer than 12 bytes
//   GLB_INVALID_MAGIC, GLB_INVALID_VERSION  (version must be 2)
//   GLB_LENGTH_TOO_SMALL                declared length no more than the header's 12 bytes
//   GLB_UNEXPECTED_END_OF_CHUNK_HEADER  the file ends inside a chunk header
//   GLB_CHUNK_LENGTH_UNALIGNED          a chunk length not a multiple of 4
//   GLB_CHUNK_TOO_BIG                   a chunk runs past the declared length
//   GLB_UNEXPECTED_FIRST_CHUNK          the first chunk is not JSON
//   GLB_EMPTY_CHUNK                     a JSON chunk of length 0
//   GLB_DUPLICATE_CHUNK                 a second JSON or BIN chunk
//   GLB_UNEXPECTED_BIN_CHUNK            a BIN chunk that is not the second chunk
//   GLB_UNEXPECTED_END_OF_CHUNK_DATA    the file ends inside a chunk's data
//   GLB_LENGTH_MISMATCH                 the file ends before the declared length, between chunks
// Chunks of unknown type after the JSON chunk are skipped (section 4.4.3: "client implementations
// must ignore chunks with unknown types"); an empty BIN chunk is allowed (it "should" be
// omitted); bytes after the declared length are ignored and counted in `extra_bytes` (the
// validator's GLB_EXTRA_DATA is a warning). Messages name the chunk ("GLB chunk 1 (BIN): ...").
Result<Container> parse_container(std::span<const unsigned char> bytes, bool named_glb);

}  // namespace skelpipe::io
