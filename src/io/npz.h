// numpy's .npy and .npz formats, without files: bytes in, arrays out and back. Private to io/;
// io/array_file.h is the interface (and states what is read and written), array_file.cc adds the
// file, the atomic write and the file name to errors.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/model/named_array.h"

namespace skelpipe::io {

// A numpy dtype string taken apart: "<f8" is {'<', 'f', 8}; "<U5" is {'<', 'U', 20} (the item
// size in bytes, 4 per code point). `order` is '<', '>' or '|' ('=' and a missing order are
// read as '<': skelpipe runs on little-endian hosts only).
struct NpyDtype {
  char order = '<';
  char kind = 'f';           // f i u b S U
  std::size_t item_size = 8; // bytes per element
};
// Errors name the dtype and why it is refused (objects: "holds Python objects, which need pickle").
Result<NpyDtype> parse_npy_dtype(std::string_view descr);
// The element kind a dtype is read into.
ArrayKind kind_of(const NpyDtype& dtype);

// The parsed header dict of a .npy member.
struct NpyHeader {
  std::string descr;
  bool fortran_order = false;
  std::vector<std::size_t> shape;
  bool structured = false;  // descr is a list of fields (kept as written in `descr`)
};
// Parses the header text (the Python dict literal after the length field). Strict: exactly the
// keys descr, fortran_order and shape, each once; whitespace, either quote, a trailing comma and
// any key order as Python's literal parser accepts them.
Result<NpyHeader> parse_npy_header(std::string_view text);

// The .npy v1.0 header numpy 1.24 writes for `descr` and `shape` (C order): magic, version, the
// length field and the padded dict, a multiple of 64 bytes long.
std::string npy_header(std::string_view descr, std::span<const std::size_t> shape);

// The .npy bytes of one array: '<f8', '<i8' or '<U<n>'. The array must be valid (sizes matching
// its shape, text in UTF-8: array_file.cc checks it).
std::string npy_bytes(const NamedArray& array);

// The arrays of an .npz archive's bytes. Errors without the file's name ("member 'x.npy': ...").
Result<std::vector<NamedArray>> read_npz(std::span<const unsigned char> archive);
// The whole .npz archive (members stored, as numpy.savez) of valid arrays.
Result<std::string> npz_bytes(std::span<const NamedArray> arrays);

// UTF-8 <-> code points, strict (no overlong forms, surrogates or values past U+10FFFF).
// Returns false on invalid UTF-8; `out` is cleared first.
bool utf8_to_code_points(std::string_view utf8, std::u32string& out);
// Appends the UTF-8 of `code_point`; false (nothing appended) when it is not a Unicode scalar value.
bool append_utf8(char32_t code_point, std::string& out);

// The element count of `shape` (1 for a 0-d array) into `count`; false when it overflows size_t.
bool element_count(std::span<const std::size_t> shape, std::size_t& count);

}  // namespace skelpipe::io
