// A test-only driver of io/array_file.h for tests/cli/test_npz_numpy.py (numpy on the other side).
// Built by tests/CMakeLists.txt, never installed or linked into skelpipe.
//   skelpipe_array_tool read FILE          prints the arrays as JSON: [{"name", "kind", "dtype",
//                                          "shape", "data"}] (non-finite reals as "nan", "inf", "-inf";
//                                          a placeholder adds "unreadable": the reason)
//   skelpipe_array_tool copy IN OUT        read_array_file(IN), then write_array_file(OUT)
//   skelpipe_array_tool list FILE          one line per array: NAME and its element count (no data)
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
  if (!(((verb == "read" || verb == "list") && argc == 3) || (verb == "copy" && argc == 4))) {
    std::cerr << "usage: skelpipe_array_tool read FILE | list FILE | copy IN OUT\n";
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
  if (verb == "list") {
    for (const skelpipe::NamedArray& a : *arrays) std::cout << a.name << " " << a.size() << "\n";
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
    json entry = {{"name", a.name}, {"kind", kind}, {"dtype", a.dtype}, {"shape", a.shape}, {"data", data}};
    if (!a.unreadable.empty()) entry["unreadable"] = a.unreadable;
    out.push_back(std::move(entry));
  }
  std::cout << out.dump(-1, ' ', false, json::error_handler_t::replace) << "\n";
  return 0;
}
