#include "io/uri.h"

#include <algorithm>
#include <array>
#include <cctype>

namespace skelpipe::io {
namespace {

constexpr std::string_view kBase64Marker = ";base64,";

int base64_value(unsigned char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

// The base64 payload of a data URI, or nullopt when it is not a base64 data URI.
std::optional<std::string_view> payload(std::string_view uri, std::string* mime) {
  if (!is_data_uri(uri)) return std::nullopt;
  std::size_t marker = uri.find(kBase64Marker);
  if (marker == std::string_view::npos) return std::nullopt;
  if (mime) *mime = std::string(uri.substr(5, marker - 5));
  return uri.substr(marker + kBase64Marker.size());
}

}  // namespace

bool is_data_uri(std::string_view uri) { return uri.substr(0, 5) == "data:"; }

std::optional<std::uint64_t> data_uri_decoded_size(std::string_view uri) {
  auto data = payload(uri, nullptr);
  if (!data) return std::nullopt;
  std::string_view d = *data;
  std::size_t padding = 0;
  while (!d.empty() && d.back() == '=' && padding < 2) {
    d.remove_suffix(1);
    ++padding;
  }
  if (d.size() % 4 == 1) return std::nullopt;
  return std::uint64_t{d.size()} / 4 * 3 + (d.size() % 4 == 0 ? 0 : d.size() % 4 - 1);
}

std::optional<std::vector<unsigned char>> decode_data_uri(std::string_view uri, std::string* mime) {
  auto data = payload(uri, mime);
  if (!data) return std::nullopt;
  std::vector<unsigned char> out;
  out.reserve(data->size() / 4 * 3);
  std::uint32_t acc = 0;
  int bits = 0;
  std::size_t i = 0;
  for (; i < data->size() && (*data)[i] != '='; ++i) {
    int v = base64_value(static_cast<unsigned char>((*data)[i]));
    if (v < 0) return std::nullopt;
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>((acc >> bits) & 0xFF));
    }
  }
  for (; i < data->size(); ++i)
    if ((*data)[i] != '=') return std::nullopt;
  return out;
}

std::filesystem::path uri_to_path(std::string_view uri) {
  std::string decoded;
  decoded.reserve(uri.size());
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
      decoded.push_back(static_cast<char>(std::stoi(std::string(uri.substr(i + 1, 2)), nullptr, 16)));
      i += 2;
    } else {
      decoded.push_back(uri[i]);
    }
  }
  return std::filesystem::path(decoded);
}

std::string path_to_uri(const std::filesystem::path& path) {
  std::string out;
  for (unsigned char c : path.generic_string()) {
    if (std::isalnum(c) || std::string_view("-._~/").find(static_cast<char>(c)) != std::string_view::npos) {
      out.push_back(static_cast<char>(c));
    } else {
      static constexpr char kHex[] = "0123456789ABCDEF";
      out += {'%', kHex[c >> 4], kHex[c & 15]};
    }
  }
  return out;
}

std::string mime_from_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".webp") return "image/webp";
  if (ext == ".ktx2") return "image/ktx2";
  return "";
}

}  // namespace skelpipe::io
