// The one accessor decoder (private to io/). Every caller that needs accessor data comes here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "io/source_document.h"
#include "skelpipe/error.h"

namespace skelpipe::io {

struct DecodedAccessor {
  std::vector<double> values;  // count * components, dense
  int components = 0;          // 1 SCALAR, 2, 3, 4 VEC, 4/9/16 MAT
  int component_type = 0;      // TINYGLTF_COMPONENT_TYPE_*
  bool normalized = false;
  bool sparse = false;
  std::size_t count = 0;
};

// The code of read_accessor()'s error when the accessor's bytes lie in a buffer without data
// (SourceDocument::buffer_known): the file is fine, it just does not hold what was asked for.
extern const char* const kDataUnknown;

// Decodes accessors[index] into doubles. Handles byteStride (0 = tightly packed), matrix column
// padding (element_size()), sparse substitution, normalized integers (glTF 2.0
// section 3.11: signed c / (2^(n-1) - 1) clamped to -1, unsigned c / (2^n - 1)), and checks every
// byte range against its bufferView and buffer before touching it, so a lying file costs no more
// memory than its real size. `where` names the referring property for messages
// ("animations[0].samplers[3].output").
// An accessor with neither bufferView nor sparse is all zeros, as glTF 2.0 3.6.2 says, and is
// decoded so: the Scene build then refuses what zeros break (key times that do not increase), and
// takes the rest (zero inverse bind matrices) as the file gives them; `validate` does not check
// such data (has_stored_data()), as the Khronos validator does not. Data in a buffer without data
// is an error naming the accessor and the buffer, with code kDataUnknown; sparse indices out of
// range or not increasing have the Khronos codes ACCESSOR_SPARSE_INDEX_OOB and
// ACCESSOR_SPARSE_INDICES_NON_INCREASING.
Result<DecodedAccessor> read_accessor(const SourceDocument& doc, int index,
                                      const std::string& where);
// The same into `out`, whose `values` keep their capacity: a caller decoding many accessors in
// turn allocates (and first-touches) its buffer once. On error `out` holds nothing useful.
Status read_accessor(const SourceDocument& doc, int index, const std::string& where,
                     DecodedAccessor& out);

// Checks that every byte accessors[index] refers to (dense and sparse parts) lies inside its
// bufferViews and buffers (their declared byteLength), without decoding anything.
Status check_accessor_bounds(const SourceDocument& doc, int index);

// True when accessors[index] holds data the file stores: it has a bufferView or sparse values, and
// every buffer they lie in has data. The data checks of `validate` skip the other accessors (all
// zeros, or unknown), as the Khronos validator does.
bool has_stored_data(const SourceDocument& doc, int index);

// The index of the first value of `values` that is NaN or infinite, or values.size(): the reader
// refuses such sampler data, validate reports it (ACCESSOR_INVALID_FLOAT).
std::size_t first_non_finite(std::span<const double> values);

// Element counts for a TINYGLTF_TYPE_*; 0 for an unknown type.
int components_of_type(int type);
// Columns of a TINYGLTF_TYPE_*: 2, 3, 4 for MAT2-4, else 1.
int columns_of_type(int type);
// Bytes one element spans in a bufferView (glTF 2.0 3.6.2.4: each matrix column starts on a 4-byte
// boundary, and no padding follows the last column): MAT2 of bytes 6, MAT3 of bytes 11, MAT3 of
// shorts 22, anything else components x component size. The bounds rule is
// byteOffset + stride * (count - 1) + element_size <= bufferView.byteLength.
std::uint64_t element_size(int type, int component_type);
// The stride of tightly packed elements (no byteStride): MAT2 of bytes 8, MAT3 of bytes 12, MAT3
// of shorts 24, else element_size().
std::uint64_t packed_stride(int type, int component_type);
// Bytes of one TINYGLTF_COMPONENT_TYPE_*; 0 for an unknown type.
int component_size(int component_type);
// "FLOAT", "UNSIGNED_SHORT", ... for messages and `inspect`.
const char* component_type_name(int component_type);

}  // namespace skelpipe::io
