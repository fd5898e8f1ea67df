// File name templates (util/file_template.h).
#include "skelpipe/util/file_template.h"

#include <vector>

namespace skelpipe {
namespace {

constexpr std::string_view kInputKeys[] = {"stem", "name", "ext", "dir"};

std::string known_list(std::span<const std::string_view> extra) {
  std::string list;
  for (std::string_view k : kInputKeys) list += (list.empty() ? "{" : ", {") + std::string(k) + "}";
  for (std::string_view k : extra) list += ", {" + std::string(k) + "}";
  return list;
}

// Calls `f(key)` for each placeholder of `tpl` and `text(part)` for the text between them.
template <typename Key, typename Text>
Status scan(std::string_view tpl, Key&& key, Text&& text) {
  for (std::size_t i = 0; i < tpl.size(); ++i) {
    if (tpl[i] != '{') {
      text(tpl[i]);
      continue;
    }
    const std::size_t close = tpl.find('}', i);
    if (close == std::string_view::npos) return fail("\"", tpl, "\": unclosed '{'");
    if (Status s = key(tpl.substr(i + 1, close - i - 1)); !s) return s;
    i = close;
  }
  return Status::ok();
}

}  // namespace

Result<std::filesystem::path> fill_file_template(std::string_view tpl, const std::filesystem::path& input,
                                                 const std::filesystem::path& base,
                                                 std::span<const TemplateValue> extra) {
  std::string out;
  Status s = scan(
      tpl,
      [&](std::string_view key) -> Status {
        if (key == "stem") out += input.stem().string();
        else if (key == "name") out += input.filename().string();
        else if (key == "ext") out += input.extension().string().substr(input.has_extension() ? 1 : 0);
        else if (key == "dir") {
          const std::filesystem::path dir =
              input.parent_path().lexically_normal().lexically_relative(base.lexically_normal());
          out += dir.empty() ? std::string(".") : dir.string();
        } else {
          for (const TemplateValue& v : extra)
            if (key == v.key) {
              out += v.value;
              return Status::ok();
            }
          std::vector<std::string_view> keys;
          for (const TemplateValue& v : extra) keys.push_back(v.key);
          return fail("\"", tpl, "\": unknown placeholder {", key, "} (use ", known_list(keys), ")");
        }
        return Status::ok();
      },
      [&](char c) { out.push_back(c); });
  if (!s) return s.error();
  return std::filesystem::path(out);
}

Status check_file_template(std::string_view tpl, std::span<const std::string_view> extra_keys) {
  return scan(
      tpl,
      [&](std::string_view key) -> Status {
        for (std::string_view k : kInputKeys)
          if (key == k) return Status::ok();
        for (std::string_view k : extra_keys)
          if (key == k) return Status::ok();
        return fail("\"", tpl, "\": unknown placeholder {", key, "} (use ", known_list(extra_keys), ")");
      },
      [](char) {});
}

bool has_placeholder(std::string_view tpl, std::string_view key) {
  return tpl.find("{" + std::string(key) + "}") != std::string_view::npos;
}

std::string file_name_part(const std::string& name, std::size_t index) {
  std::string out;
  for (char ch : name) {
    const bool keep = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                      ch == '.' || ch == '_' || ch == '-';
    out.push_back(keep ? ch : '_');
  }
  if (out.empty() || out == "." || out == "..") return std::to_string(index);
  return out;
}

}  // namespace skelpipe
