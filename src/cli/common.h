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

// Reads IN for a verb that will write OUT, and prints its warnings. Refuses OUT being IN (skelpipe
// never overwrites its input). On failure prints the error, sets `exit_code` (2 for OUT = IN, 1
// for an unreadable input) and returns nullopt.
std::optional<io::Asset> load_input(const std::string& in, const std::string& out, int& exit_code);

// Appends the shortest decimal form of `v` that reads back as the same double.
inline void append_number(std::string& out, double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

// "1 channel", "2 channels": `n`, then `noun` with an s unless `n` is 1.
inline std::string counted(std::size_t n, std::string_view noun) {
  return std::to_string(n) + " " + std::string(noun) + (n == 1 ? "" : "s");
}

// Appends `s` as a JSON string literal.
void append_json_string(std::string& out, std::string_view s);

}  // namespace skelpipe::cli
