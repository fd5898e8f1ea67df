// Helpers shared by the verbs.
#pragma once

#include <charconv>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>
#include <string_view>

#include "skelpipe/error.h"
#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/stages/stage.h"
#include "skelpipe/util/counted.h"  // counted(): "1 file", "2 files"
#include "skelpipe/util/file_identity.h"

namespace skelpipe::cli {

// Prints "error: MESSAGE" on stderr (one line, as every verb reports errors).
void print_error(const Error& error);
// Prints each warning as "warning: FILE: MESSAGE" on stderr.
void print_warnings(const io::Asset& asset);
// Prints each of a stage's warnings as "SEVERITY: FILE: TEXT" (StageWarning::text()) on stderr.
void print_warnings(const StageReport& report, const std::filesystem::path& file);

// Reads a glTF file; on failure prints the error and returns nullopt.
std::optional<io::Asset> load(const std::string& path);

// Reads IN for a verb that will write OUT, and prints its warnings. Refuses, before anything is
// written, a write of OUT (the main file, its .bin, its image copies) that would replace IN or a
// file IN refers to, or an existing sidecar that is not a part of a previous OUT
// (io::check_write). On failure prints the error, sets `exit_code` (2 for a refused OUT, 1 for an
// unreadable input) and returns nullopt.
std::optional<io::Asset> load_input(const std::string& in, const std::string& out, int& exit_code);

// The animations `which` names in `asset`: "all" (every one, possibly none), an index, or a name
// (every animation of that name), in file order. When nothing matches, prints an error listing the
// file's animations and returns nullopt (a data error: exit 1).
std::optional<std::vector<std::size_t>> select_animations(const io::Asset& asset,
                                                          const std::string& which);
// Refuses (prints the error naming both files, returns false) a file the verb writes besides its
// glTF output (a report, an export: `role` says which, e.g. "--out") that would replace one of
// `reads` (io::asset_files, io::files_read) or one of `writes`.
bool may_write(const std::filesystem::path& path, std::string_view role, std::span<const NamedFile> reads,
               std::span<const NamedFile> writes = {});

// Appends the shortest decimal form of `v` that reads back as the same double.
inline void append_number(std::string& out, double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

// Appends `s` as a JSON string literal.
void append_json_string(std::string& out, std::string_view s);

}  // namespace skelpipe::cli
