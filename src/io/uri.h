// URI handling for glTF buffers and images (private to io/).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace skelpipe::io {

bool is_data_uri(std::string_view uri);
// Bytes a base64 data URI decodes to, without decoding it; nullopt when it is not base64.
std::optional<std::uint64_t> data_uri_decoded_size(std::string_view uri);
// Decodes a base64 data URI; nullopt when malformed. `mime` receives its media type.
std::optional<std::vector<unsigned char>> decode_data_uri(std::string_view uri, std::string* mime);
// A relative URI reference as a path: percent-decoded, '/' separators.
std::filesystem::path uri_to_path(std::string_view uri);
// A path as a relative URI reference: '/' separators, reserved characters percent-encoded.
std::string path_to_uri(const std::filesystem::path& path);
// "image/png" etc. from a file name's extension; empty when unknown.
std::string mime_from_extension(const std::filesystem::path& path);

}  // namespace skelpipe::io
