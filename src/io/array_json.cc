#include "io/array_json.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>

#include "io/json_text.h"
#include "io/npz.h"

namespace skelpipe::io {

namespace {

using nlohmann::json;

Result<NamedArray> array_from_json(const std::string& name, const json& entry) {
  if (!entry.is_object()) return fail("is a JSON ", entry.type_name(), ", expected an object with dtype, shape and data");
  for (const char* key : {"dtype", "shape", "data"})
    if (!entry.contains(key)) return fail("has no \"", key, "\"");
  for (const auto& [key, _] : entry.items())
    if (key != "dtype" && key != "shape" && key != "data") return fail("unexpected key \"", key, "\"");
  const json& dtype_json = entry["dtype"];
  if (!dtype_json.is_string()) return fail("\"dtype\" is not a string");
  const std::string descr = dtype_json.get<std::string>();
  auto dtype = parse_npy_dtype(descr);
  if (!dtype) return dtype.error();
  NamedArray a;
  a.name = name;
  a.kind = kind_of(*dtype);
  a.dtype = descr;
  const json& shape = entry["shape"];
  if (!shape.is_array()) return fail("\"shape\" is not a list");
  for (const json& d : shape) {
    if (!d.is_number_unsigned()) return fail("\"shape\" holds ", d.dump(), ", not a non-negative integer");
    a.shape.push_back(d.get<std::size_t>());
  }
  const json& data = entry["data"];
  if (!data.is_array()) return fail("\"data\" is not a list");
  std::size_t count = 0;
  if (!element_count(a.shape, count) || count != data.size())
    return fail("\"data\" has ", data.size(), " elements; the shape ", shape.dump(), " holds ",
                element_count(a.shape, count) ? std::to_string(count) : std::string("more than memory"));
  std::size_t i = 0;
  switch (a.kind) {
    case ArrayKind::real:
      a.real.reserve(count);
      for (const json& v : data) {
        if (!v.is_number()) return fail("element ", i, " is ", v.dump(), ", not a number");
        a.real.push_back(v.get<double>());
        ++i;
      }
      break;
    case ArrayKind::integer:
      a.integer.reserve(count);
      for (const json& v : data) {
        if (v.is_boolean() && dtype->kind == 'b') {
          a.integer.push_back(v.get<bool>() ? 1 : 0);
        } else if (v.is_number_unsigned()) {
          if (v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
            return fail("element ", i, " is ", v.dump(), ", larger than int64 holds");
          a.integer.push_back(static_cast<std::int64_t>(v.get<std::uint64_t>()));
        } else if (v.is_number_integer()) {
          a.integer.push_back(v.get<std::int64_t>());
        } else {
          return fail("element ", i, " is ", v.dump(), ", not an integer");
        }
        ++i;
      }
      break;
    case ArrayKind::text:
      a.text.reserve(count);
      for (const json& v : data) {
        if (!v.is_string()) return fail("element ", i, " is ", v.dump(), ", not a string");
        a.text.push_back(v.get<std::string>());
        ++i;
      }
      break;
  }
  return a;
}

// A JSON string literal of valid UTF-8.
void append_quoted(std::string& out, const std::string& s) { out += json(s).dump(); }

}  // namespace

Result<std::vector<NamedArray>> read_array_json(std::string_view text) {
  if (text.empty()) return fail("empty file (expected ", kArrayJsonFormat, " JSON)");
  auto doc = parse_json(text);
  if (!doc) return doc.error();
  const json& root = *doc;
  const auto format = root.find("format");
  if (format == root.end() || !format->is_string() || format->get<std::string>() != kArrayJsonFormat)
    return fail("\"format\" is ", format == root.end() ? std::string("missing") : format->dump(), "; expected \"",
                kArrayJsonFormat, "\"");
  const auto arrays = root.find("arrays");
  if (arrays == root.end() || !arrays->is_object()) return fail("\"arrays\" is missing or not an object");
  std::vector<NamedArray> out;
  out.reserve(arrays->size());
  for (const auto& [name, entry] : arrays->items()) {
    auto a = array_from_json(name, entry);
    if (!a) return a.error().at("array '" + name + "'");
    out.push_back(std::move(*a));
  }
  return out;
}

Result<std::string> array_json_text(std::span<const NamedArray> arrays) {
  std::string out = "{\n  \"format\": \"";
  out += kArrayJsonFormat;
  out += "\",\n  \"arrays\": {";
  char number[32];
  for (std::size_t k = 0; k < arrays.size(); ++k) {
    const NamedArray& a = arrays[k];
    out += k ? ",\n    " : "\n    ";
    append_quoted(out, a.name);
    out += ": {\"dtype\": \"";
    std::size_t width = 1;
    if (a.kind == ArrayKind::text) {
      std::u32string points;
      for (const std::string& s : a.text) {
        utf8_to_code_points(s, points);
        width = std::max(width, points.size());
      }
    }
    out += a.kind == ArrayKind::real ? "<f8" : a.kind == ArrayKind::integer ? "<i8" : "<U" + std::to_string(width);
    out += "\", \"shape\": [";
    for (std::size_t d = 0; d < a.shape.size(); ++d) {
      if (d) out += ", ";
      out += std::to_string(a.shape[d]);
    }
    out += "], \"data\": [";
    switch (a.kind) {
      case ArrayKind::real:
        for (std::size_t i = 0; i < a.real.size(); ++i) {
          if (!std::isfinite(a.real[i]))
            return fail("array '", a.name, "': element ", i, " is ", a.real[i], "; JSON has no NaN or infinity");
          if (i) out += ", ";
          // The shortest text that reads back as the same double ("-0" would read as the
          // integer 0: negative zero keeps its sign as "-0.0").
          if (a.real[i] == 0 && std::signbit(a.real[i])) {
            out += "-0.0";
            continue;
          }
          const auto r = std::to_chars(number, number + sizeof number, a.real[i]);
          out.append(number, r.ptr);
        }
        break;
      case ArrayKind::integer:
        for (std::size_t i = 0; i < a.integer.size(); ++i) {
          if (i) out += ", ";
          const auto r = std::to_chars(number, number + sizeof number, a.integer[i]);
          out.append(number, r.ptr);
        }
        break;
      case ArrayKind::text:
        for (std::size_t i = 0; i < a.text.size(); ++i) {
          if (i) out += ", ";
          append_quoted(out, a.text[i]);
        }
        break;
    }
    out += "]}";
  }
  out += arrays.empty() ? "}\n}\n" : "\n  }\n}\n";
  return out;
}

}  // namespace skelpipe::io
