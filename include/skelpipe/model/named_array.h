// Named n-dimensional arrays: what a NumPy .npz archive (or skelpipe's .json twin of it) holds,
// as plain data. The twists stage builds them, io/ writes and reads them (io/array_file.h), the
// SMPL / AMASS importer interprets them; none of those sees the file format.
//
// Elements are in C order (the last index varies fastest). Three element kinds, which is what
// pose files need: real numbers (float16/32/64 read into double), integers (any width and
// signedness, and booleans, read into int64) and text (numpy's unicode and byte strings, as UTF-8).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace skelpipe {

enum class ArrayKind { real, integer, text };

struct NamedArray {
  std::string name;                  // the key numpy.load gives ("poses" for member poses.npy)
  ArrayKind kind = ArrayKind::real;
  std::vector<std::size_t> shape;    // empty: a 0-d array (one element)
  std::vector<double> real;          // kind real: the elements
  std::vector<std::int64_t> integer; // kind integer
  std::vector<std::string> text;     // kind text
  // As read: numpy's dtype string ("<f4", "<f8", "|S6", "<U12", "|b1"); empty for an array built
  // in memory. Written files use "<f8", "<i8" and "<U<n>" (n the longest text, in code points).
  std::string dtype;
  // Non-empty: the file holds this member but its elements could not be read, and this says why
  // (an .npz member of Python objects, which need pickle; complex, structured or other dtypes).
  // The array has its name, `dtype` (numpy's descr) and `shape` as the header gives them and no
  // elements. Like numpy.load(allow_pickle=False), a file with such members still opens; a user
  // of the array fails with this reason, one that does not need it lists it as ignored. Such an
  // array cannot be written (io/array_file.h refuses it).
  std::string unreadable;

  // The number of elements the shape holds (1 for a 0-d array).
  std::size_t size() const {
    std::size_t n = 1;
    for (std::size_t d : shape) n *= d;
    return n;
  }
};

// Builders for arrays that are written (the element vector's size must equal the shape's).
NamedArray real_array(std::string name, std::vector<std::size_t> shape, std::vector<double> values);
NamedArray integer_array(std::string name, std::vector<std::size_t> shape, std::vector<std::int64_t> values);
NamedArray text_array(std::string name, std::vector<std::size_t> shape, std::vector<std::string> values);

// The array called `name`, or nullptr.
const NamedArray* find_array(std::span<const NamedArray> arrays, std::string_view name);

}  // namespace skelpipe
