// The one accessor decoder (private to io/). Every caller that needs accessor data comes here.
#pragma once

#include <cstddef>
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

// Decodes accessors[index] into doubles. Handles byteStride (0 = tightly packed), matrix column
// padding, sparse substitution (bufferView absent means zeros), normalized integers (glTF 2.0
// section 3.11: signed c / (2^(n-1) - 1) clamped to -1, unsigned c / (2^n - 1)), and checks every
// byte range against its bufferView and buffer before touching it, so a lying file costs no more
// memory than its real size. `where` names the referring property for messages
// ("animations[0].samplers[3].output").
Result<DecodedAccessor> read_accessor(const SourceDocument& doc, int index,
                                      const std::string& where);
// The same into `out`, whose `values` keep their capacity: a caller decoding many accessors in
// turn allocates (and first-touches) its buffer once. On error `out` holds nothing useful.
Status read_accessor(const SourceDocument& doc, int index, const std::string& where,
                     DecodedAccessor& out);

// Checks that every byte accessors[index] refers to (dense and sparse parts) lies inside its
// bufferViews and buffers, without decoding anything.
Status check_accessor_bounds(const SourceDocument& doc, int index);

// The index of the first value of `values` that is NaN or infinite, or values.size(): the reader
// refuses such sampler data, validate reports it (ACCESSOR_INVALID_FLOAT).
std::size_t first_non_finite(std::span<const double> values);

// Element counts for a TINYGLTF_TYPE_*; 0 for an unknown type.
int components_of_type(int type);
// Bytes of one TINYGLTF_COMPONENT_TYPE_*; 0 for an unknown type.
int component_size(int component_type);
// "FLOAT", "UNSIGNED_SHORT", ... for messages and `inspect`.
const char* component_type_name(int component_type);

}  // namespace skelpipe::io
