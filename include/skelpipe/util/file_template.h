// File name templates, the one filler for every file a run names from its input: the pipeline's
// `output` and the files stages write beside it (twists' export, pose_mesh's meshes, report's
// pages). Placeholders: {stem} (the input's file name without extension), {name} (its file name),
// {ext} (extension without the dot), {dir} (the input's folder relative to the base: "." for a
// file in the base itself, "a/b" two levels down, so `out/{dir}/{stem}.glb` mirrors the input
// tree), plus the placeholders a caller adds ({animation}, {time}...).
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "skelpipe/error.h"

namespace skelpipe {

struct TemplateValue {
  std::string_view key;  // without braces: "animation"
  std::string value;
};

// `tpl` filled for `input`, whose {dir} is relative to `base` (both absolute, or both relative to
// one folder), and for `extra`. An unknown placeholder or an unclosed '{' is an error naming the
// known ones.
Result<std::filesystem::path> fill_file_template(std::string_view tpl, const std::filesystem::path& input,
                                                 const std::filesystem::path& base,
                                                 std::span<const TemplateValue> extra = {});

// Checks a template before any input is known: every placeholder is {stem}, {name}, {ext}, {dir}
// or one of `extra_keys`; every '{' is closed.
Status check_file_template(std::string_view tpl, std::span<const std::string_view> extra_keys = {});

bool has_placeholder(std::string_view tpl, std::string_view key);

// A name (an animation's, a skin's) as part of a file name: [A-Za-z0-9._-] kept, the rest '_';
// the index when nothing of it would be left ("", "." and "..").
std::string file_name_part(const std::string& name, std::size_t index);

}  // namespace skelpipe
