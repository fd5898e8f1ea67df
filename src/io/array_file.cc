#include "skelpipe/io/array_file.h"

#include <algorithm>
#include <cctype>
#include <set>
#include <string>

#include "io/array_json.h"
#include "io/file_bytes.h"
#include "io/npz.h"
#include "skelpipe/io/atomic_file.h"

namespace skelpipe::io {

namespace {

enum class ArrayFileType { npz, json };

Result<ArrayFileType> file_type(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".npz") return ArrayFileType::npz;
  if (ext == ".json") return ArrayFileType::json;
  return fail(file.string(), ": unknown array file type '", ext.empty() ? file.filename().string() : ext,
              "'; skelpipe reads and writes .npz (numpy) and .json (", kArrayJsonFormat, ")");
}

Status check_arrays_to_write(std::span<const NamedArray> arrays) {
  std::set<std::string_view> names;
  std::u32string points;
  for (const NamedArray& a : arrays) {
    if (a.name.empty()) return fail("an array without a name");
    if (a.name.find_first_of(std::string_view("/\\\0", 3)) != std::string::npos)
      return fail("array '", a.name, "': a name with '/', '\\' or NUL cannot be an .npz member");
    if (!names.insert(a.name).second) return fail("array '", a.name, "' twice");
    if (!a.unreadable.empty()) return fail("array '", a.name, "' was not read (", a.unreadable, "), so it cannot be written");
    std::size_t count = 0;
    const std::size_t have = a.kind == ArrayKind::real ? a.real.size()
                             : a.kind == ArrayKind::integer ? a.integer.size()
                                                            : a.text.size();
    if (!element_count(a.shape, count) || count != have)
      return fail("array '", a.name, "': ", have, " elements for a shape that holds ",
                  element_count(a.shape, count) ? std::to_string(count) : std::string("more than memory"));
    for (std::size_t i = 0; i < a.text.size() && a.kind == ArrayKind::text; ++i)
      if (!utf8_to_code_points(a.text[i], points)) return fail("array '", a.name, "': element ", i, " is not valid UTF-8");
  }
  return {};
}

}  // namespace

Result<std::vector<NamedArray>> read_array_file(const std::filesystem::path& file) {
  auto type = file_type(file);
  if (!type) return type.error();
  auto bytes = read_file_bytes(file);
  if (!bytes) return bytes.error().at(file.string());
  auto arrays = *type == ArrayFileType::npz
                    ? read_npz((*bytes)->bytes())
                    : read_array_json(std::string_view(reinterpret_cast<const char*>((*bytes)->data()), (*bytes)->size()));
  if (!arrays) return arrays.error().at(file.string());
  return arrays;
}

Result<std::string> array_file_bytes(const std::filesystem::path& file, std::span<const NamedArray> arrays) {
  auto type = file_type(file);
  if (!type) return type.error();
  if (Status s = check_arrays_to_write(arrays); !s) return s.error().at(file.string());
  auto bytes = *type == ArrayFileType::npz ? npz_bytes(arrays) : array_json_text(arrays);
  if (!bytes) return bytes.error().at(file.string());
  return bytes;
}

Status write_array_file(const std::filesystem::path& file, std::span<const NamedArray> arrays) {
  auto bytes = array_file_bytes(file, arrays);
  if (!bytes) return bytes.error();
  return write_file_atomic(file, std::span<const char>(bytes->data(), bytes->size()));
}

}  // namespace skelpipe::io
