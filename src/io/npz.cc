#include "io/npz.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <set>
#include <utility>

#include <zip.h>

#include "skelpipe/io/array_file.h"

namespace skelpipe::io {

static_assert(std::endian::native == std::endian::little, "the .npy reader and writer assume a little-endian host");

namespace {

constexpr std::string_view kMagic = "\x93NUMPY";
constexpr std::size_t kAlign = 64;
// numpy 1.24 pads the header so that the first axis can grow to this many digits in place.
constexpr std::size_t kGrowthAxisMaxDigits = 21;
// Deflate turns at most 258 bytes into one 2-bit code: about 1032 : 1. A member whose directory
// claims more than that from its compressed size is not a deflate stream (or is a zip bomb).
constexpr std::uint64_t kMaxDeflateRatio = 1032;

// ---- the header dict (a Python literal) --------------------------------------------------------

class Literal {
 public:
  explicit Literal(std::string_view text) : s_(text) {}
  void skip_space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r' ||
                              s_[i_] == '\f' || s_[i_] == '\v'))
      ++i_;
  }
  bool eat(char c) {
    skip_space();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  bool at_end() {
    skip_space();
    return i_ == s_.size();
  }
  char peek() {
    skip_space();
    return i_ < s_.size() ? s_[i_] : '\0';
  }
  std::size_t position() const { return i_; }
  // A quoted string without escapes (numpy's keys and dtype strings have none).
  Result<std::string> string() {
    skip_space();
    if (i_ >= s_.size() || (s_[i_] != '\'' && s_[i_] != '"')) return here("expected a quoted string");
    const char quote = s_[i_++];
    const std::size_t start = i_;
    while (i_ < s_.size() && s_[i_] != quote) {
      if (s_[i_] == '\\' || s_[i_] == '\n') return here("escapes and line breaks in strings are not read");
      ++i_;
    }
    if (i_ >= s_.size()) return here("unterminated string");
    return std::string(s_.substr(start, i_++ - start));
  }
  Result<std::string> word() {
    skip_space();
    const std::size_t start = i_;
    while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_')) ++i_;
    if (start == i_) return here("expected a value");
    return std::string(s_.substr(start, i_ - start));
  }
  Result<std::size_t> integer() {
    skip_space();
    const std::size_t start = i_;
    std::size_t value = 0;
    while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9') {
      const std::size_t digit = static_cast<std::size_t>(s_[i_] - '0');
      if (value > (std::numeric_limits<std::size_t>::max() - digit) / 10) return here("dimension too large");
      value = value * 10 + digit;
      ++i_;
    }
    if (start == i_) return here("expected a non-negative integer");
    if (i_ - start > 1 && s_[start] == '0') return here("an integer with a leading zero");  // Python refuses it
    if (i_ < s_.size() && (std::isalpha(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_' || s_[i_] == '.'))
      return here("expected a non-negative integer");
    return value;
  }
  // A bracketed literal ('[' ... ']', nesting '[]' and '()', strings as string() reads them),
  // skipped and returned as written: a structured dtype's list of fields.
  Result<std::string> bracketed() {
    skip_space();
    const std::size_t start = i_;
    int depth = 0;
    while (i_ < s_.size()) {
      const char c = s_[i_];
      if (c == '\'' || c == '"') {
        if (auto str = string(); !str) return str.error();
        continue;
      }
      ++i_;
      if (c == '[' || c == '(') ++depth;
      if ((c == ']' || c == ')') && --depth == 0) return std::string(s_.substr(start, i_ - start));
    }
    return here("unterminated list");
  }
  Error here(std::string_view what) const { return fail("header dict, character ", i_ + 1, ": ", what); }

 private:
  std::string_view s_;
  std::size_t i_ = 0;
};

// ---- elements ------------------------------------------------------------------------------------

template <typename T>
T load(const unsigned char* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if (swap) {
    if constexpr (sizeof(T) == 2) v = std::bit_cast<T>(__builtin_bswap16(std::bit_cast<std::uint16_t>(v)));
    if constexpr (sizeof(T) == 4) v = std::bit_cast<T>(__builtin_bswap32(std::bit_cast<std::uint32_t>(v)));
    if constexpr (sizeof(T) == 8) v = std::bit_cast<T>(__builtin_bswap64(std::bit_cast<std::uint64_t>(v)));
  }
  return v;
}

double half_to_double(std::uint16_t h) {
  const int sign = (h >> 15) ? -1 : 1;
  const int exponent = (h >> 10) & 0x1f;
  const int mantissa = h & 0x3ff;
  if (exponent == 0) return sign * std::ldexp(mantissa, -24);
  if (exponent == 31)
    return mantissa ? std::numeric_limits<double>::quiet_NaN() : sign * std::numeric_limits<double>::infinity();
  return sign * std::ldexp(mantissa + 1024, exponent - 25);
}

// Element `i` in file order -> its position in C order, for a Fortran-order member.
template <typename T>
void fortran_to_c(std::vector<T>& values, std::span<const std::size_t> shape) {
  if (shape.size() < 2) return;
  std::vector<std::size_t> c_stride(shape.size(), 1), index(shape.size(), 0);
  for (std::size_t k = shape.size() - 1; k > 0; --k) c_stride[k - 1] = c_stride[k] * shape[k];
  std::vector<T> out(values.size());
  std::size_t c = 0;
  for (std::size_t f = 0; f < values.size(); ++f) {
    out[c] = std::move(values[f]);
    for (std::size_t k = 0; k < shape.size(); ++k) {  // the first index varies fastest in Fortran order
      c += c_stride[k];
      if (++index[k] < shape[k]) break;
      c -= c_stride[k] * shape[k];
      index[k] = 0;
    }
  }
  values = std::move(out);
}

Status decode_elements(NamedArray& a, const NpyDtype& t, const unsigned char* data, std::size_t count) {
  const bool swap = t.order == '>';
  switch (t.kind) {
    case 'f':
      a.real.resize(count);
      for (std::size_t i = 0; i < count; ++i) {
        const unsigned char* p = data + i * t.item_size;
        a.real[i] = t.item_size == 2   ? half_to_double(load<std::uint16_t>(p, swap))
                    : t.item_size == 4 ? static_cast<double>(load<float>(p, swap))
                                       : load<double>(p, swap);
      }
      return {};
    case 'i':
    case 'u':
    case 'b':
      a.integer.resize(count);
      for (std::size_t i = 0; i < count; ++i) {
        const unsigned char* p = data + i * t.item_size;
        std::int64_t v = 0;
        if (t.kind == 'i') {
          v = t.item_size == 1   ? load<std::int8_t>(p, false)
              : t.item_size == 2 ? load<std::int16_t>(p, swap)
              : t.item_size == 4 ? load<std::int32_t>(p, swap)
                                 : load<std::int64_t>(p, swap);
        } else if (t.kind == 'b') {
          if (*p > 1) return fail("element ", i, " is the byte ", int{*p}, ", not a boolean (0 or 1)");
          v = *p;
        } else {
          const std::uint64_t u = t.item_size == 1   ? load<std::uint8_t>(p, false)
                                  : t.item_size == 2 ? load<std::uint16_t>(p, swap)
                                  : t.item_size == 4 ? load<std::uint32_t>(p, swap)
                                                     : load<std::uint64_t>(p, swap);
          if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
            return fail("element ", i, " is ", u, ", larger than int64 holds");
          v = static_cast<std::int64_t>(u);
        }
        a.integer[i] = v;
      }
      return {};
    case 'S':
      a.text.resize(count);
      for (std::size_t i = 0; i < count; ++i) {
        const char* p = reinterpret_cast<const char*>(data + i * t.item_size);
        std::size_t n = t.item_size;
        while (n > 0 && p[n - 1] == '\0') --n;
        a.text[i].assign(p, n);
      }
      return {};
    case 'U': {
      a.text.resize(count);
      const std::size_t chars = t.item_size / 4;
      for (std::size_t i = 0; i < count; ++i) {
        const unsigned char* p = data + i * t.item_size;
        std::size_t n = chars;
        while (n > 0 && load<std::uint32_t>(p + (n - 1) * 4, false) == 0) --n;
        std::string& s = a.text[i];
        for (std::size_t k = 0; k < n; ++k) {
          const std::uint32_t cp = load<std::uint32_t>(p + k * 4, swap);
          if (!append_utf8(static_cast<char32_t>(cp), s))
            return fail("element ", i, ", character ", k, ": ", cp, " is not a Unicode code point");
        }
      }
      return {};
    }
    default:
      return fail("dtype kind '", t.kind, "' is not read");
  }
}

std::string shape_repr(std::span<const std::size_t> shape) {
  std::string s = "(";
  for (std::size_t k = 0; k < shape.size(); ++k) {
    if (k) s += ", ";
    s += std::to_string(shape[k]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

std::string member_error(const char* what, zip_error_t* error) {
  return std::string(what) + zip_error_strerror(error);
}

// Reads exactly `n` bytes of an open member into `out`.
Status read_member(zip_file_t* file, unsigned char* out, std::uint64_t n) {
  std::uint64_t done = 0;
  while (done < n) {
    const zip_int64_t got = zip_fread(file, out + done, n - done);
    if (got < 0) return fail("cannot be read: ", zip_file_strerror(file));
    if (got == 0) return fail("ends after ", done, " of the ", n, " bytes the zip directory gives");
    done += static_cast<std::uint64_t>(got);
  }
  return {};
}

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
struct ZipFileCloser {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};

// What the members read so far will take in memory once decoded (io/array_file.h's limits).
struct DecodedBudget {
  std::uint64_t bytes = 0;
};

// One member, header first: its shape is checked against the directory's size, and its decoded
// size against the budget, before the data is allocated. A member of a dtype that is not read
// comes back as a placeholder (NamedArray::unreadable), its data unread, as numpy.load opens it.
Result<NamedArray> read_member_array(zip_t* zip, zip_uint64_t index, const zip_stat_t& st, std::string name,
                                     DecodedBudget& budget) {
  std::unique_ptr<zip_file_t, ZipFileCloser> file(zip_fopen_index(zip, index, 0));
  if (!file) return fail("cannot be opened: ", zip_strerror(zip));
  const std::uint64_t size = st.size;
  unsigned char prefix[12];
  if (size < 10) return fail("is ", size, " bytes, too short for a .npy header");
  if (Status s = read_member(file.get(), prefix, 10); !s) return s.error();
  if (std::memcmp(prefix, kMagic.data(), kMagic.size()) != 0) return fail("is not a .npy array (no \\x93NUMPY magic)");
  const int major = prefix[6];
  std::size_t prefix_size = 10;
  std::uint64_t header_size = prefix[8] | (std::uint64_t{prefix[9]} << 8);
  if (major == 2 || major == 3) {
    if (size < 12) return fail("is ", size, " bytes, too short for a .npy version ", major, " header");
    if (Status s = read_member(file.get(), prefix + 10, 2); !s) return s.error();
    prefix_size = 12;
    header_size |= (std::uint64_t{prefix[10]} << 16) | (std::uint64_t{prefix[11]} << 24);
  } else if (major != 1) {
    return fail(".npy format version ", major, ".", int{prefix[7]}, " is not read (1.0, 2.0 and 3.0 are)");
  }
  if (header_size > kMaxNpyHeaderBytes)
    return fail("its .npy header claims ", header_size, " bytes; skelpipe reads headers of at most ",
                kMaxNpyHeaderBytes, " (numpy's are under 200)");
  if (header_size > size - prefix_size)
    return fail("its .npy header claims ", header_size, " bytes; the member has ", size - prefix_size, " after the prefix");
  std::string header_text(header_size, '\0');
  if (Status s = read_member(file.get(), reinterpret_cast<unsigned char*>(header_text.data()), header_size); !s)
    return s.error();
  auto header = parse_npy_header(header_text);
  if (!header) return header.error().at(".npy header");
  NamedArray a;
  a.name = std::move(name);
  a.shape = header->shape;
  a.dtype = header->descr;
  auto dtype = header->structured
                   ? Result<NpyDtype>(fail("a structured dtype (a list of fields) is not read; skelpipe reads "
                                           "plain arrays only"))
                   : parse_npy_dtype(header->descr);
  if (!dtype) {
    a.unreadable = dtype.error().message();
    return a;
  }
  if (dtype->item_size == 0)
    return fail("dtype '", header->descr, "' has elements of 0 bytes, which skelpipe refuses (numpy writes 'S1' / 'U1' at least)");
  std::size_t count = 0, bytes = 0;
  const std::uint64_t data_size = size - prefix_size - header_size;
  if (!element_count(header->shape, count) || __builtin_mul_overflow(count, dtype->item_size, &bytes) ||
      bytes != data_size)
    return fail("shape ", shape_repr(header->shape), " of dtype '", header->descr, "' does not fit the member's ",
                data_size, " bytes of data");
  const bool is_text = kind_of(*dtype) == ArrayKind::text;
  if (is_text && count > kMaxTextElements)
    return fail("holds ", count, " strings; skelpipe reads text arrays of at most ", kMaxTextElements);
  // Decoded: a double or int64 per element; a std::string plus at most the item size of UTF-8 per
  // text element (4 bytes per UTF-32 unit, 1 per byte of 'S'); the raw data meanwhile.
  const std::uint64_t per_element = is_text ? sizeof(std::string) + dtype->item_size : 8;
  std::uint64_t decoded = 0;
  if (__builtin_mul_overflow(std::uint64_t{count}, per_element, &decoded) ||
      __builtin_add_overflow(decoded, data_size, &decoded) || __builtin_add_overflow(budget.bytes, decoded, &budget.bytes) ||
      budget.bytes > kMaxDecodedArrayBytes)
    return fail("decodes to ", count, " elements of ", per_element, " bytes in memory; with the members before it that "
                "is more than ", kMaxDecodedArrayBytes, " bytes, skelpipe's limit for one file");
  std::vector<unsigned char> data(data_size);
  if (Status s = read_member(file.get(), data.data(), data_size); !s) return s.error();
  unsigned char extra;
  const zip_int64_t more = zip_fread(file.get(), &extra, 1);
  if (more < 0) return fail("cannot be read: ", zip_file_strerror(file.get()));
  if (more > 0) return fail("decompresses to more bytes than the zip directory's ", size);

  a.kind = kind_of(*dtype);
  if (Status s = decode_elements(a, *dtype, data.data(), count); !s) return s.error();
  if (header->fortran_order) {
    fortran_to_c(a.real, a.shape);
    fortran_to_c(a.integer, a.shape);
    fortran_to_c(a.text, a.shape);
  }
  return a;
}

}  // namespace

bool element_count(std::span<const std::size_t> shape, std::size_t& count) {
  count = 1;
  for (std::size_t d : shape)
    if (__builtin_mul_overflow(count, d, &count)) return false;
  return true;
}

bool append_utf8(char32_t cp, std::string& out) {
  if (cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
  return true;
}

bool utf8_to_code_points(std::string_view s, std::u32string& out) {
  out.clear();
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char b = static_cast<unsigned char>(s[i]);
    std::size_t n = 0;
    char32_t cp = 0, min = 0;
    if (b < 0x80) { n = 1; cp = b; }
    else if ((b & 0xE0) == 0xC0) { n = 2; cp = b & 0x1F; min = 0x80; }
    else if ((b & 0xF0) == 0xE0) { n = 3; cp = b & 0x0F; min = 0x800; }
    else if ((b & 0xF8) == 0xF0) { n = 4; cp = b & 0x07; min = 0x10000; }
    else return false;
    if (i + n > s.size()) return false;
    for (std::size_t k = 1; k < n; ++k) {
      const unsigned char c = static_cast<unsigned char>(s[i + k]);
      if ((c & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (c & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    out += cp;
    i += n;
  }
  return true;
}

Result<NpyDtype> parse_npy_dtype(std::string_view descr) {
  NpyDtype t;
  std::string_view rest = descr;
  if (!rest.empty() && (rest[0] == '<' || rest[0] == '>' || rest[0] == '|' || rest[0] == '=')) {
    t.order = rest[0] == '=' ? '<' : rest[0];
    rest.remove_prefix(1);
  }
  if (rest.empty()) return fail("dtype '", descr, "' is not a numpy dtype string");
  t.kind = rest[0];
  rest.remove_prefix(1);
  if (t.kind == 'O')
    return fail("holds Python objects, which need pickle; skelpipe reads plain arrays only (numpy.savez of plain "
                "arrays), not dtype '", descr, "'");
  std::size_t n = 0;
  if (rest.empty() || rest.size() > 9 || !std::all_of(rest.begin(), rest.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return fail("dtype '", descr, "' is not read (plain float, integer, bool, bytes and unicode dtypes are)");
  for (char c : rest) n = n * 10 + static_cast<std::size_t>(c - '0');
  const bool ok = (t.kind == 'f' && (n == 2 || n == 4 || n == 8)) ||
                  ((t.kind == 'i' || t.kind == 'u') && (n == 1 || n == 2 || n == 4 || n == 8)) ||
                  (t.kind == 'b' && n == 1) || t.kind == 'S' || t.kind == 'U';
  if (!ok) return fail("dtype '", descr, "' is not read (plain float, integer, bool, bytes and unicode dtypes are)");
  t.item_size = t.kind == 'U' ? n * 4 : n;
  return t;
}

ArrayKind kind_of(const NpyDtype& t) {
  if (t.kind == 'f') return ArrayKind::real;
  if (t.kind == 'S' || t.kind == 'U') return ArrayKind::text;
  return ArrayKind::integer;
}

Result<NpyHeader> parse_npy_header(std::string_view text) {
  Literal in(text);
  NpyHeader h;
  bool seen_descr = false, seen_order = false, seen_shape = false;
  if (!in.eat('{')) return in.here("expected '{'");
  while (!in.eat('}')) {
    auto key = in.string();
    if (!key) return key.error();
    if (!in.eat(':')) return in.here("expected ':'");
    if (*key == "descr") {
      if (seen_descr) return in.here("key 'descr' twice");
      seen_descr = true;
      h.structured = in.peek() == '[';
      auto v = h.structured ? in.bracketed() : in.string();
      if (!v) return v.error();
      h.descr = std::move(*v);
    } else if (*key == "fortran_order") {
      if (seen_order) return in.here("key 'fortran_order' twice");
      seen_order = true;
      auto v = in.word();
      if (!v) return v.error();
      if (*v != "True" && *v != "False") return in.here("fortran_order is neither True nor False");
      h.fortran_order = *v == "True";
    } else if (*key == "shape") {
      if (seen_shape) return in.here("key 'shape' twice");
      seen_shape = true;
      if (!in.eat('(')) return in.here("shape is not a tuple");
      bool comma = true;  // a tuple of one needs its comma: "(3)" is the integer 3
      std::size_t items = 0;
      while (!in.eat(')')) {
        if (!comma) return in.here("expected ',' or ')' in shape");
        auto d = in.integer();
        if (!d) return d.error();
        h.shape.push_back(*d);
        ++items;
        comma = in.eat(',');
      }
      if (items == 1 && !comma) return in.here("shape (n) is an integer, not a tuple");
    } else {
      return in.here("unexpected key '" + *key + "'");
    }
    if (!in.eat(',')) {
      if (!in.eat('}')) return in.here("expected ',' or '}'");
      break;
    }
  }
  if (!in.at_end()) return in.here("text after the dict");
  if (!seen_descr || !seen_order || !seen_shape)
    return fail("header dict lacks ", !seen_descr ? "'descr'" : !seen_order ? "'fortran_order'" : "'shape'");
  return h;
}

std::string npy_header(std::string_view descr, std::span<const std::size_t> shape) {
  std::string dict = "{'descr': '" + std::string(descr) + "', 'fortran_order': False, 'shape': " + shape_repr(shape) + ", }";
  if (!shape.empty()) dict.append(kGrowthAxisMaxDigits - std::to_string(shape[0]).size(), ' ');
  const std::size_t unpadded = kMagic.size() + 2 + 2 + dict.size() + 1;
  dict.append(kAlign - unpadded % kAlign, ' ');
  dict += '\n';
  std::string out(kMagic);
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(dict.size() & 0xff);
  out += static_cast<char>(dict.size() >> 8);
  return out + dict;
}

std::string npy_bytes(const NamedArray& a) {
  std::string out;
  switch (a.kind) {
    case ArrayKind::real:
      out = npy_header("<f8", a.shape);
      out.append(reinterpret_cast<const char*>(a.real.data()), a.real.size() * sizeof(double));
      break;
    case ArrayKind::integer:
      out = npy_header("<i8", a.shape);
      out.append(reinterpret_cast<const char*>(a.integer.data()), a.integer.size() * sizeof(std::int64_t));
      break;
    case ArrayKind::text: {
      std::vector<std::u32string> points(a.text.size());
      std::size_t width = 1;
      for (std::size_t i = 0; i < a.text.size(); ++i) {
        const bool valid = utf8_to_code_points(a.text[i], points[i]);
        SKELPIPE_ASSERT(valid, "text checked before writing");
        (void)valid;
        width = std::max(width, points[i].size());
      }
      out = npy_header("<U" + std::to_string(width), a.shape);
      const std::size_t start = out.size();
      out.resize(start + points.size() * width * 4, '\0');
      for (std::size_t i = 0; i < points.size(); ++i)
        std::memcpy(out.data() + start + i * width * 4, points[i].data(), points[i].size() * 4);
      break;
    }
  }
  return out;
}

Result<std::vector<NamedArray>> read_npz(std::span<const unsigned char> archive) {
  // libzip opens an empty buffer as an empty archive; numpy.load refuses an empty file, so does this.
  if (archive.empty()) return fail("empty file, not a zip archive (an .npz is numpy's zip of NAME.npy members)");
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* source = zip_source_buffer_create(archive.data(), archive.size(), 0, &error);
  if (!source) {
    Error e = fail(member_error("cannot be read as a zip archive: ", &error));
    zip_error_fini(&error);
    return e;
  }
  std::unique_ptr<zip_t, ZipCloser> zip(zip_open_from_source(source, ZIP_RDONLY | ZIP_CHECKCONS, &error));
  if (!zip) {
    zip_source_free(source);
    const bool not_zip = zip_error_code_zip(&error) == ZIP_ER_NOZIP;
    Error e = not_zip ? fail("not a zip archive, or a truncated one (no end of central directory); an .npz is "
                             "numpy's zip of NAME.npy members")
                      : fail(member_error("damaged zip archive: ", &error));
    zip_error_fini(&error);
    return e;
  }
  zip_error_fini(&error);

  const zip_int64_t entries = zip_get_num_entries(zip.get(), 0);
  std::vector<NamedArray> arrays;
  std::set<std::string> names;
  std::uint64_t total = 0;
  DecodedBudget budget;
  for (zip_int64_t i = 0; i < entries; ++i) {
    const zip_uint64_t index = static_cast<zip_uint64_t>(i);
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(zip.get(), index, 0, &st) != 0) return fail("zip entry ", i, ": ", zip_strerror(zip.get()));
    const std::string member = (st.valid & ZIP_STAT_NAME) ? st.name : "";
    if (member.size() <= 4 || !member.ends_with(".npy"))
      return fail("member '", member, "' is not a NAME.npy array; an .npz holds .npy members only");
    std::string name = member.substr(0, member.size() - 4);
    auto at = [&](const Error& e) { return e.at("array '" + name + "'"); };
    if (!names.insert(name).second) return at(fail("appears twice"));
    const zip_uint64_t need = ZIP_STAT_SIZE | ZIP_STAT_COMP_SIZE | ZIP_STAT_COMP_METHOD | ZIP_STAT_ENCRYPTION_METHOD;
    if ((st.valid & need) != need) return at(fail("the zip directory lacks its sizes"));
    if (st.encryption_method != ZIP_EM_NONE) return at(fail("is encrypted"));
    if (st.comp_method != ZIP_CM_STORE && st.comp_method != ZIP_CM_DEFLATE)
      return at(fail("compression method ", st.comp_method, " is not read (stored and deflated members are)"));
    if (st.size > kMaxArrayMemberBytes)
      return at(fail("is ", st.size, " bytes uncompressed; skelpipe reads members of at most ", kMaxArrayMemberBytes));
    if (st.comp_method == ZIP_CM_STORE ? st.size != st.comp_size : st.size > st.comp_size * kMaxDeflateRatio + 1024)
      return at(fail("the zip directory claims ", st.size, " bytes from ", st.comp_size,
                     " compressed bytes, which no ", st.comp_method == ZIP_CM_STORE ? "stored" : "deflated",
                     " member holds (a damaged file or a zip bomb)"));
    total += st.size;
    if (total > kMaxArrayFileBytes)
      return at(fail("the members hold more than ", kMaxArrayFileBytes, " bytes uncompressed, skelpipe's limit"));
    auto a = read_member_array(zip.get(), index, st, name, budget);
    if (!a) return at(a.error());
    arrays.push_back(std::move(*a));
  }
  return arrays;
}

Result<std::string> npz_bytes(std::span<const NamedArray> arrays) {
  std::vector<std::string> members;
  members.reserve(arrays.size());
  for (const NamedArray& a : arrays) members.push_back(npy_bytes(a));

  zip_error_t error;
  zip_error_init(&error);
  auto give_up = [&](const std::string& what) {
    Error e = fail(what);
    zip_error_fini(&error);
    return e;
  };
  zip_source_t* memory = zip_source_buffer_create(nullptr, 0, 0, &error);
  if (!memory) return give_up(member_error("cannot make the zip archive: ", &error));
  zip_t* zip = zip_open_from_source(memory, ZIP_TRUNCATE, &error);
  if (!zip) {
    zip_source_free(memory);
    return give_up(member_error("cannot make the zip archive: ", &error));
  }
  zip_source_keep(memory);  // the archive's bytes stay in `memory` after zip_close
  // A fixed time stamp, so that the same arrays give the same bytes.
  constexpr time_t kStamp = 946684800;  // 2000-01-01
  for (std::size_t i = 0; i < arrays.size(); ++i) {
    zip_source_t* s = zip_source_buffer(zip, members[i].data(), members[i].size(), 0);
    const std::string member = arrays[i].name + ".npy";
    const zip_int64_t index = s ? zip_file_add(zip, member.c_str(), s, ZIP_FL_ENC_UTF_8) : -1;
    if (index < 0) {
      if (s) zip_source_free(s);
      Error e = fail("array '", arrays[i].name, "': cannot add it to the zip archive: ", zip_strerror(zip));
      zip_discard(zip);
      zip_source_free(memory);
      zip_error_fini(&error);
      return e;
    }
    zip_set_file_compression(zip, static_cast<zip_uint64_t>(index), ZIP_CM_STORE, 0);
    zip_file_set_mtime(zip, static_cast<zip_uint64_t>(index), kStamp, 0);
  }
  if (zip_close(zip) != 0) {
    Error e = fail("cannot make the zip archive: ", zip_strerror(zip));
    zip_discard(zip);
    zip_source_free(memory);
    zip_error_fini(&error);
    return e;
  }
  zip_stat_t st;
  zip_stat_init(&st);
  std::string bytes;
  bool ok = zip_source_open(memory) == 0;
  if (ok && zip_source_stat(memory, &st) == 0 && (st.valid & ZIP_STAT_SIZE)) {
    bytes.resize(st.size);
    ok = zip_source_read(memory, bytes.data(), st.size) == static_cast<zip_int64_t>(st.size);
  } else {
    ok = false;
  }
  zip_source_close(memory);
  zip_source_free(memory);
  zip_error_fini(&error);
  if (!ok) return fail("cannot read back the zip archive built in memory");
  return bytes;
}

}  // namespace skelpipe::io
