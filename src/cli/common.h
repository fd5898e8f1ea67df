// Helpers shared by the verbs.
#pragma once

#include <charconv>
#include <optional>
#include <string>

#include "skelpipe/error.h"
#include "skelpipe/io/gltf_reader.h"

namespace skelpipe::cli {

// Prints "error: MESSAGE" on stderr (one line, as every verb reports errors).
void print_error(const Error& error);
// Prints each warning as "warning: FILE: MESSAGE" on stderr.
void print_warnings(const io::Asset& asset);

// Reads a glTF file; on failure prints the error and returns nullopt.
std::optional<io::Asset> load(const std::string& path);

// Appends the shortest decimal form of `v` that reads back as the same double.
inline void append_number(std::string& out, double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

// Appends `s` as a JSON string literal.
void append_json_string(std::string& out, std::string_view s);

}  // namespace skelpipe::cli
