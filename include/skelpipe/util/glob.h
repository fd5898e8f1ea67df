// Pattern matching on paths and names.
#pragma once

#include <string_view>

namespace skelpipe {

// Whether `path` (generic form, '/' separators) matches a glob `pattern`: `*` and `?` within a
// path component, `**` for any number of components, `[abc]`, `[a-z]`, `[!a]` classes.
bool glob_match(std::string_view pattern, std::string_view path);

// Whether `text` matches `pattern` where only `*` is special (any run of characters, '/'
// included); for glTF paths such as "animations[0].channels[*]", whose brackets are literal.
bool wildcard_match(std::string_view pattern, std::string_view text);

}  // namespace skelpipe
