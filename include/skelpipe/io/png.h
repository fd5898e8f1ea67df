// PNG files of an Image (mesh/raster.h), through stb_image_write (Debian's libstb).
#pragma once

#include <string>

#include "skelpipe/error.h"
#include "skelpipe/mesh/raster.h"

namespace skelpipe::io {

// The bytes of a PNG file holding `image` (8-bit RGB). Errors for an empty image.
Result<std::string> png_bytes(const Image& image);

}  // namespace skelpipe::io
