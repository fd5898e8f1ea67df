// PNG through stb_image_write (io/png.h). libstb holds the implementation; the header only
// declares it here.
#include "skelpipe/io/png.h"

#include <stb_image_write.h>

namespace skelpipe::io {

Result<std::string> png_bytes(const Image& image) {
  if (image.width <= 0 || image.height <= 0) return fail("an empty image has no PNG");
  std::string out;
  auto append = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
  };
  if (!stbi_write_png_to_func(append, &out, image.width, image.height, 3, image.rgb.data(), image.width * 3))
    return fail("stb_image_write could not encode a ", image.width, "x", image.height, " PNG");
  return out;
}

}  // namespace skelpipe::io
