// A test-only driver of io/array_file.h for tests/cli/test_npz_numpy.py (numpy on the other side).
// Built by tests/CMakeLists.txt, never installed or linked into skelpipe.
//   skelpipe_array_tool read FILE          prints the arrays as JSON: [{"name", "kind", "dtype",
//                                          "shape", "data"}] (non-finite reals as "nan", "inf", "-inf")
//   skelpipe_array_tool copy IN OUT        read_array_file(IN), then write_array_file(OUT)
// Errors: the message on stderr, exit 1.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string_view>

#include <nlohmann/json.hpp>

#include "skelpipe/io/array_file.h"

int main(int argc, char** argv) {
  using nlohmann::json;
  const std::string_view verb = argc > 1 ? argv[1] : "";
  if (!((verb == "read" && argc == 3) || (verb == "copy" && argc == 4))) {
    std::cerr << "usage: skelpipe_array_tool read FILE | copy IN OUT\n";
    return 2;
  }
  auto arrays = skelpipe::io::read_array_file(argv[2]);
  if (!arrays) {
    std::cerr << "error: " << arrays.error().message() << "\n";
    return 1;
  }
  if (verb == "copy") {
    if (auto s = skelpipe::io::write_array_file(argv[3], *arrays); !s) {
      std::cerr << "error: " << s.error().message() << "\n";
      return 1;
    }
    return 0;
  }
  json out = json::array();
  for (const skelpipe::NamedArray& a : *arrays) {
    json data = json::array();
    if (a.kind == skelpipe::ArrayKind::real) {
      for (double v : a.real) {
        if (std::isnan(v)) data.push_back("nan");
        else if (std::isinf(v)) data.push_back(v > 0 ? "inf" : "-inf");
        else data.push_back(v);
      }
    } else if (a.kind == skelpipe::ArrayKind::integer) {
      for (auto v : a.integer) data.push_back(v);
    } else {
      for (const auto& v : a.text) data.push_back(v);
    }
    const char* kind = a.kind == skelpipe::ArrayKind::real ? "real" : a.kind == skelpipe::ArrayKind::integer ? "integer" : "text";
    out.push_back({{"name", a.name}, {"kind", kind}, {"dtype", a.dtype}, {"shape", a.shape}, {"data", data}});
  }
  std::cout << out.dump(-1, ' ', false, json::error_handler_t::replace) << "\n";
  return 0;
}
