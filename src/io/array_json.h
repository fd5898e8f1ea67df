// skelpipe's .json twin of an .npz (format "skelpipe-arrays/1"), without files. Private to io/;
// io/array_file.h is the interface and states the format.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/model/named_array.h"

namespace skelpipe::io {

constexpr std::string_view kArrayJsonFormat = "skelpipe-arrays/1";

// The arrays of a .json text, in name order. Errors without the file's name.
Result<std::vector<NamedArray>> read_array_json(std::string_view text);
// The .json text of valid arrays (array_file.cc checks them), in their order; NaN and infinities
// are refused, naming the array and the element.
Result<std::string> array_json_text(std::span<const NamedArray> arrays);

}  // namespace skelpipe::io
