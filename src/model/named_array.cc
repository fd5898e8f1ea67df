#include "skelpipe/model/named_array.h"

#include <cassert>
#include <utility>

namespace skelpipe {

NamedArray real_array(std::string name, std::vector<std::size_t> shape, std::vector<double> values) {
  NamedArray a;
  a.name = std::move(name);
  a.kind = ArrayKind::real;
  a.shape = std::move(shape);
  a.real = std::move(values);
  assert(a.real.size() == a.size());
  return a;
}

NamedArray integer_array(std::string name, std::vector<std::size_t> shape, std::vector<std::int64_t> values) {
  NamedArray a;
  a.name = std::move(name);
  a.kind = ArrayKind::integer;
  a.shape = std::move(shape);
  a.integer = std::move(values);
  assert(a.integer.size() == a.size());
  return a;
}

NamedArray text_array(std::string name, std::vector<std::size_t> shape, std::vector<std::string> values) {
  NamedArray a;
  a.name = std::move(name);
  a.kind = ArrayKind::text;
  a.shape = std::move(shape);
  a.text = std::move(values);
  assert(a.text.size() == a.size());
  return a;
}

const NamedArray* find_array(std::span<const NamedArray> arrays, std::string_view name) {
  for (const NamedArray& a : arrays)
    if (a.name == name) return &a;
  return nullptr;
}

}  // namespace skelpipe
