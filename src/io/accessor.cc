#include "io/accessor.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <compare>
#include <cstddef>
#include <cstring>
#include <iterator>
#include <limits>
#include <optional>
#include <span>
#include <type_traits>

namespace skelpipe::io {

const char* const kDataUnknown = "DATA_UNKNOWN";

int components_of_type(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

int columns_of_type(int type) {
  switch (type) {
    case TINYGLTF_TYPE_MAT2: return 2;
    case TINYGLTF_TYPE_MAT3: return 3;
    case TINYGLTF_TYPE_MAT4: return 4;
    default: return 1;
  }
}

namespace {

// Bytes of one column of `rows` components, padded to 4 for a matrix (glTF 2.0 3.6.2.4).
std::uint64_t column_bytes(int rows, int columns, int component_type) {
  const auto bytes = static_cast<std::uint64_t>(component_size(component_type)) * static_cast<std::uint64_t>(rows);
  return columns == 1 ? bytes : (bytes + 3u) & ~std::uint64_t{3};
}

std::uint64_t element_bytes(int components, int columns, int component_type) {
  const int rows = components / columns;
  return column_bytes(rows, columns, component_type) * static_cast<std::uint64_t>(columns - 1) +
         static_cast<std::uint64_t>(component_size(component_type)) * static_cast<std::uint64_t>(rows);
}

}  // namespace

std::uint64_t element_size(int type, int component_type) {
  return element_bytes(components_of_type(type), columns_of_type(type), component_type);
}

std::uint64_t packed_stride(int type, int component_type) {
  const int columns = columns_of_type(type);
  return column_bytes(components_of_type(type) / columns, columns, component_type) *
         static_cast<std::uint64_t>(columns);
}

int component_size(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

const char* component_type_name(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
    default: return "unknown";
  }
}

namespace {

// One component of type T at `p` (possibly unaligned; memcpy keeps that defined) as a double,
// normalized integers mapped as glTF 2.0 section 3.11 says.
template <typename T>
double component_value(const unsigned char* p, bool normalized) {
  T c;
  std::memcpy(&c, p, sizeof(T));
  if constexpr (std::is_same_v<T, float>) {
    return c;
  } else if constexpr (std::is_signed_v<T>) {
    constexpr double kMax = static_cast<double>(std::numeric_limits<T>::max());
    return normalized ? std::max(c / kMax, -1.0) : c;
  } else {
    constexpr double kMax = static_cast<double>(std::numeric_limits<T>::max());
    return normalized ? c / kMax : c;
  }
}

// A contiguous byte range of a buffer, checked: [view.byteOffset + offset, +length) inside both
// the bufferView and the buffer's data.
struct ByteRange {
  const unsigned char* data = nullptr;
  std::uint64_t length = 0;
};

// With `need_data`, a buffer without data (SourceDocument::buffer_known) is an error naming it;
// without, only the declared lengths are checked and `data` is null for such a buffer.
Result<ByteRange> view_range(const SourceDocument& doc, int view_index, const std::string& what,
                             bool need_data) {
  const tinygltf::Model& model = doc.model;
  if (view_index < 0 || static_cast<std::size_t>(view_index) >= model.bufferViews.size())
    return fail(what, ": bufferView ", view_index, " does not exist (", model.bufferViews.size(),
                " bufferViews)");
  const tinygltf::BufferView& view = model.bufferViews[static_cast<std::size_t>(view_index)];
  if (view.buffer < 0 || static_cast<std::size_t>(view.buffer) >= doc.buffers.size())
    return fail("bufferViews[", view_index, "].buffer: buffer ", view.buffer, " does not exist");
  const auto b = static_cast<std::size_t>(view.buffer);
  const bool known = b >= doc.buffer_known.size() || doc.buffer_known[b];
  const std::uint64_t size = b < doc.buffer_lengths.size() ? doc.buffer_lengths[b] : doc.buffers[b].size();
  std::uint64_t end = std::uint64_t{view.byteOffset} + view.byteLength;
  if (view.byteOffset > size || end > size)
    return fail("bufferViews[", view_index, "]: bytes [", view.byteOffset, ", ", end,
                ") run past buffers[", view.buffer, "] (", size, " bytes)");
  if (!known && need_data)
    return fail(what, ": its data is in buffers[", view.buffer,
                "], which has none (no uri, and not the GLB BIN chunk)")
        .with_code(kDataUnknown);
  if (!known) return ByteRange{nullptr, view.byteLength};
  return ByteRange{doc.buffers[b].data() + view.byteOffset, view.byteLength};
}

// Where `count` elements of an accessor (or of its sparse part) lie, after checking that every byte
// of them is inside the bufferView and the buffer.
struct ElementLayout {
  const unsigned char* base = nullptr;
  std::uint64_t stride = 0;
  std::uint64_t column_stride = 0;  // matrices only
  int rows = 1;
  int columns = 1;
};

Result<ElementLayout> check_layout(const SourceDocument& doc, int view_index,
                                   std::uint64_t byte_offset, std::uint64_t count, int components,
                                   int columns, int component_type, const std::string& what,
                                   bool need_data) {
  auto range = view_range(doc, view_index, what, need_data);
  if (!range) return range.error();
  const tinygltf::BufferView& view = doc.model.bufferViews[static_cast<std::size_t>(view_index)];
  const auto csize = static_cast<std::uint64_t>(component_size(component_type));
  ElementLayout layout;
  layout.columns = columns;
  layout.rows = components / columns;
  // glTF 2.0 3.6.2.4: matrix columns start on 4-byte boundaries (matters for byte MAT2/3 and short
  // MAT3). An element spans its padded columns but the last one's padding: a MAT2 of bytes is 6
  // bytes (2 + 2 padding + 2), its tightly packed stride 8, so 2 elements need 8 + 6 = 14 bytes.
  layout.column_stride = column_bytes(layout.rows, columns, component_type);
  const std::uint64_t element = element_bytes(components, columns, component_type);
  layout.stride = view.byteStride != 0 ? view.byteStride
                                       : layout.column_stride * static_cast<std::uint64_t>(columns);
  if (view.byteStride != 0 && view.byteStride < element)
    return fail(what, ": bufferViews[", view_index, "].byteStride ", view.byteStride,
                " is smaller than one element (", element, " bytes)");
  if ((byte_offset + view.byteOffset) % csize != 0)
    return fail(what, ": byteOffset ", byte_offset, " + bufferViews[", view_index, "].byteOffset ",
                view.byteOffset, " is not a multiple of the component size ", csize);
  // count <= 2^32 and stride <= 2^32 here in practice; the division form cannot overflow anyway.
  if (count > 0 && (byte_offset > range->length || element > range->length - byte_offset ||
                    (count - 1) > (range->length - byte_offset - element) / layout.stride))
    return fail(what, ": ", count, " elements of ", element, " bytes (stride ", layout.stride,
                ") from byte ", byte_offset, " run past bufferViews[", view_index, "], which has ",
                range->length, " bytes");
  if (range->data) layout.base = range->data + byte_offset;
  return layout;
}

// Tightly packed components of type T read as doubles, as a random-access iterator: handed to
// vector::insert(), the output is sized once and each double constructed in place, one pass over
// memory (a zero-filled vector overwritten afterwards costs two).
template <typename T>
class PackedComponents {
 public:
  using iterator_category = std::random_access_iterator_tag;
  using value_type = double;
  using difference_type = std::ptrdiff_t;
  using pointer = const double*;
  using reference = double;

  PackedComponents() = default;
  PackedComponents(const unsigned char* p, bool normalized) : p_(p), normalized_(normalized) {}
  double operator*() const { return component_value<T>(p_, normalized_); }
  double operator[](difference_type n) const { return *(*this + n); }
  PackedComponents& operator++() { return *this += 1; }
  PackedComponents operator++(int) { PackedComponents old = *this; *this += 1; return old; }
  PackedComponents& operator--() { return *this -= 1; }
  PackedComponents operator--(int) { PackedComponents old = *this; *this -= 1; return old; }
  PackedComponents& operator+=(difference_type n) {
    p_ += n * static_cast<difference_type>(sizeof(T));
    return *this;
  }
  PackedComponents& operator-=(difference_type n) { return *this += -n; }
  friend PackedComponents operator+(PackedComponents a, difference_type n) { return a += n; }
  friend PackedComponents operator+(difference_type n, PackedComponents a) { return a += n; }
  friend PackedComponents operator-(PackedComponents a, difference_type n) { return a -= n; }
  friend difference_type operator-(const PackedComponents& a, const PackedComponents& b) {
    return (a.p_ - b.p_) / static_cast<difference_type>(sizeof(T));
  }
  friend bool operator==(const PackedComponents& a, const PackedComponents& b) { return a.p_ == b.p_; }
  friend auto operator<=>(const PackedComponents& a, const PackedComponents& b) { return a.p_ <=> b.p_; }

 private:
  const unsigned char* p_ = nullptr;
  bool normalized_ = false;
};

// Strided and matrix layouts go through a chunk on the stack, appended to the reserved output.
constexpr std::size_t kChunk = 1024;

template <typename T>
void append_elements(const ElementLayout& layout, std::uint64_t count, bool normalized,
                     std::vector<double>& out) {
  const auto per_element = static_cast<std::size_t>(layout.rows * layout.columns);
  if (layout.columns == 1 && layout.stride == sizeof(T) * per_element) {
    // Tightly packed (the common case): one run of components.
    const PackedComponents<T> first(layout.base, normalized);
    out.insert(out.end(), first, first + static_cast<std::ptrdiff_t>(count * per_element));
    return;
  }
  double chunk[kChunk];
  std::size_t filled = 0;
  for (std::uint64_t e = 0; e < count; ++e) {
    if (filled + per_element > kChunk) {
      out.insert(out.end(), chunk, chunk + filled);
      filled = 0;
    }
    const unsigned char* element = layout.base + e * layout.stride;
    for (int col = 0; col < layout.columns; ++col)
      for (int row = 0; row < layout.rows; ++row)
        chunk[filled++] = component_value<T>(element + static_cast<std::uint64_t>(col) * layout.column_stride +
                                                 static_cast<std::uint64_t>(row) * sizeof(T),
                                             normalized);
  }
  out.insert(out.end(), chunk, chunk + filled);
}

// Appends `count` elements laid out as `layout` to `out` (count * components doubles), dispatching
// on the component type once rather than per component.
void append_elements(const ElementLayout& layout, std::uint64_t count, int component_type,
                     bool normalized, std::vector<double>& out) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return append_elements<float>(layout, count, normalized, out);
    case TINYGLTF_COMPONENT_TYPE_BYTE: return append_elements<std::int8_t>(layout, count, normalized, out);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return append_elements<std::uint8_t>(layout, count, normalized, out);
    case TINYGLTF_COMPONENT_TYPE_SHORT: return append_elements<std::int16_t>(layout, count, normalized, out);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return append_elements<std::uint16_t>(layout, count, normalized, out);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return append_elements<std::uint32_t>(layout, count, normalized, out);
    default: out.insert(out.end(), count * static_cast<std::uint64_t>(layout.rows * layout.columns), 0.0);
  }
}

}  // namespace

Status check_accessor_bounds(const SourceDocument& doc, int index) {
  const tinygltf::Model& model = doc.model;
  const std::string what = "accessors[" + std::to_string(index) + "]";
  if (static_cast<std::size_t>(index) < doc.accessor_unusable.size() &&
      doc.accessor_unusable[static_cast<std::size_t>(index)])
    return Status::ok();  // nothing of it is read (read_accessor() refuses it)
  const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(index)];
  const int components = components_of_type(a.type);
  if (components == 0) return fail(what, ".type: unknown accessor type ", a.type);
  if (component_size(a.componentType) == 0)
    return fail(what, ".componentType: unknown component type ", a.componentType);
  const int columns = columns_of_type(a.type);
  if (a.bufferView >= 0) {
    auto layout = check_layout(doc, a.bufferView, a.byteOffset, a.count, components, columns,
                               a.componentType, what, false);
    if (!layout) return layout.error();
  }
  if (a.sparse.isSparse && a.sparse.count > 0) {
    const auto n = static_cast<std::uint64_t>(a.sparse.count);
    if (component_size(a.sparse.indices.componentType) == 0)
      return fail(what, ".sparse.indices.componentType: unknown component type");
    auto indices = check_layout(doc, a.sparse.indices.bufferView,
                                static_cast<std::uint64_t>(a.sparse.indices.byteOffset), n, 1, 1,
                                a.sparse.indices.componentType, what + ".sparse.indices", false);
    if (!indices) return indices.error();
    auto values = check_layout(doc, a.sparse.values.bufferView,
                               static_cast<std::uint64_t>(a.sparse.values.byteOffset), n, components,
                               columns, a.componentType, what + ".sparse.values", false);
    if (!values) return values.error();
  }
  return Status::ok();
}

bool has_stored_data(const SourceDocument& doc, int index) {
  const tinygltf::Model& model = doc.model;
  if (index < 0 || static_cast<std::size_t>(index) >= model.accessors.size()) return false;
  if (static_cast<std::size_t>(index) < doc.accessor_unusable.size() &&
      doc.accessor_unusable[static_cast<std::size_t>(index)])
    return false;
  const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(index)];
  auto known = [&](int view) {
    if (view < 0 || static_cast<std::size_t>(view) >= model.bufferViews.size()) return false;
    const int b = model.bufferViews[static_cast<std::size_t>(view)].buffer;
    return b >= 0 && static_cast<std::size_t>(b) < doc.buffers.size() &&
           (static_cast<std::size_t>(b) >= doc.buffer_known.size() || doc.buffer_known[static_cast<std::size_t>(b)]);
  };
  if (a.bufferView < 0 && !a.sparse.isSparse) return false;
  if (a.bufferView >= 0 && !known(a.bufferView)) return false;
  return !a.sparse.isSparse || (known(a.sparse.indices.bufferView) && known(a.sparse.values.bufferView));
}

Status read_accessor(const SourceDocument& doc, int index, const std::string& where,
                     DecodedAccessor& out) {
  const tinygltf::Model& model = doc.model;
  out.values.clear();
  if (index < 0 || static_cast<std::size_t>(index) >= model.accessors.size())
    return fail(where, ": accessor ", index, " does not exist (", model.accessors.size(),
                " accessors)");
  const std::string what = where + " (accessors[" + std::to_string(index) + "])";
  if (static_cast<std::size_t>(index) < doc.accessor_unusable.size() &&
      doc.accessor_unusable[static_cast<std::size_t>(index)])
    return fail(what, ": its type or componentType is not one glTF defines");
  const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(index)];
  out.components = components_of_type(a.type);
  out.component_type = a.componentType;
  out.normalized = a.normalized;
  out.sparse = a.sparse.isSparse;
  out.count = a.count;
  if (out.components == 0) return fail(what, ": unknown accessor type ", a.type);
  if (component_size(a.componentType) == 0)
    return fail(what, ": unknown componentType ", a.componentType);
  if (a.normalized && (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                       a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
    return fail(what, ": normalized is not allowed with ", component_type_name(a.componentType));
  const int columns = columns_of_type(a.type);

  // Check every byte range before allocating, so a lying count costs nothing. An accessor without a
  // bufferView (zeros, then sparse values if any) is the one case where count is not backed by
  // bytes: its values (doubles) are capped by the bytes of data the file holds (64 KiB at least):
  // one value per byte is more than real files need (a morph target of zeros has as many values as
  // its base positions, which take 4 bytes each), and the decoded size stays 8 times the file's.
  const std::uint64_t elements = a.count;
  const auto ncomp = static_cast<std::uint64_t>(out.components);
  std::optional<ElementLayout> dense;
  if (a.bufferView >= 0) {
    auto layout = check_layout(doc, a.bufferView, a.byteOffset, elements, out.components, columns,
                               a.componentType, what, true);
    if (!layout) return layout.error();
    dense = *layout;
  } else {
    std::uint64_t total_bytes = 0;
    for (std::span<const unsigned char> b : doc.buffers) total_bytes += b.size();
    if (elements * ncomp > std::max<std::uint64_t>(total_bytes, 1u << 16))
      return fail(what, ": count ", a.count, " (", elements * ncomp, " values, no bufferView) is larger than the "
                  "file's ", total_bytes, " bytes of data can describe");
  }
  if (dense) {
    out.values.reserve(elements * ncomp);
    append_elements(*dense, elements, a.componentType, a.normalized, out.values);
  } else {
    out.values.assign(elements * ncomp, 0.0);
  }

  if (a.sparse.isSparse) {
    const std::string sp = what + ".sparse";
    if (a.sparse.count < 1 || static_cast<std::uint64_t>(a.sparse.count) > elements)
      return fail(sp, ".count: ", a.sparse.count, " must be in [1, accessor count ", a.count, "]");
    const auto n = static_cast<std::uint64_t>(a.sparse.count);
    const int itype = a.sparse.indices.componentType;
    if (itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
        itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      return fail(sp, ".indices.componentType: ", itype, " is not an unsigned integer type");
    auto index_layout = check_layout(doc, a.sparse.indices.bufferView,
                                     static_cast<std::uint64_t>(a.sparse.indices.byteOffset), n, 1,
                                     1, itype, sp + ".indices", true);
    if (!index_layout) return index_layout.error();
    auto value_layout = check_layout(doc, a.sparse.values.bufferView,
                                     static_cast<std::uint64_t>(a.sparse.values.byteOffset), n,
                                     out.components, columns, a.componentType, sp + ".values", true);
    if (!value_layout) return value_layout.error();
    std::vector<double> indices;
    indices.reserve(n);
    append_elements(*index_layout, n, itype, false, indices);
    std::vector<double> values;
    values.reserve(n * ncomp);
    append_elements(*value_layout, n, a.componentType, a.normalized, values);
    for (std::uint64_t i = 0; i < n; ++i) {
      const auto idx = static_cast<std::uint64_t>(indices[i]);
      if (idx >= elements)
        return fail(sp, ".indices[", i, "]: index ", idx, " is out of range (count ", a.count, ")")
            .with_code("ACCESSOR_SPARSE_INDEX_OOB");
      if (i > 0 && idx <= static_cast<std::uint64_t>(indices[i - 1]))
        return fail(sp, ".indices[", i, "]: index ", idx, " is not greater than the one before (",
                    static_cast<std::uint64_t>(indices[i - 1]), ")")
            .with_code("ACCESSOR_SPARSE_INDICES_NON_INCREASING");
      std::copy_n(values.data() + i * ncomp, ncomp, out.values.data() + idx * ncomp);
    }
  }
  return Status::ok();
}

// The index of the first value that is not finite, or values.size(). The scan is integer
// arithmetic on the exponent bits, which SSE2 has (a double or 64-bit compare would need later
// instruction sets): (bits & exponent) + 1 ulp of exponent carries into the sign bit exactly when
// the exponent is all ones (inf, NaN). No branch, four independent lanes: the common case finds
// nothing and this runs at load speed; the exact index is looked for only when there is one.
std::size_t first_non_finite(std::span<const double> values) {
  constexpr std::uint64_t kExponent = 0x7FF0000000000000ull, kExponentUlp = 0x0010000000000000ull;
  auto lane = [&](std::size_t i) {
    return (std::bit_cast<std::uint64_t>(values[i]) & kExponent) + kExponentUlp;
  };
  std::uint64_t a = 0, b = 0, c = 0, d = 0;
  std::size_t i = 0;
  for (; i + 4 <= values.size(); i += 4) {
    a |= lane(i);
    b |= lane(i + 1);
    c |= lane(i + 2);
    d |= lane(i + 3);
  }
  for (; i < values.size(); ++i) a |= lane(i);
  if (((a | b | c | d) >> 63) == 0) return values.size();
  for (std::size_t k = 0; k < values.size(); ++k)
    if (!std::isfinite(values[k])) return k;
  return values.size();
}

Result<DecodedAccessor> read_accessor(const SourceDocument& doc, int index,
                                      const std::string& where) {
  DecodedAccessor out;
  if (Status s = read_accessor(doc, index, where, out); !s) return s.error();
  return out;
}

}  // namespace skelpipe::io
