// A software rasteriser for pictures of posed meshes (the report's contact sheets): orthographic
// projection, a z-buffer, flat shading by each triangle's normal. No GPU, no window, deterministic
// to the bit for the same input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "skelpipe/math/types.h"

namespace skelpipe {

// 8-bit RGB, row-major from the top-left pixel.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3
  Image() = default;
  Image(int w, int h, std::uint8_t grey);
  std::uint8_t* at(int x, int y) { return &rgb[(static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3]; }
  // Copies `tile` with its top-left corner at (x, y), clipped to this image.
  void paste(const Image& tile, int x, int y);
};

// Where the camera looks from: front (from +Z towards -Z, X to the right, Y up: glTF's forward
// facing the viewer) or side (from +X towards -X, Z to the left... i.e. -Z to the right, Y up).
enum class View { front, side };

// The 2D frame a picture shows: the world rectangle [x0, x1] x [y0, y1] in view coordinates,
// fitted into the tile with its aspect kept (so several frames of one clip share one scale).
struct ViewBox {
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
};
// View coordinates of a world point: (right, up, towards the camera).
Vec3 view_coordinates(View view, const Vec3& p);
// The box holding every point of `positions` in `view`, grown by `margin` of its size.
void extend_view_box(View view, std::span<const Vec3> positions, ViewBox& box, bool& empty);

// Draws the triangles into `image` (which keeps what is there where nothing is drawn): each
// triangle flat-shaded, colour `rgb` times (0.25 + 0.75 |n . light|), light from the camera's
// upper left; nearer triangles hide farther ones.
void draw_mesh(Image& image, View view, const ViewBox& box, std::span<const Vec3> positions,
               std::span<const std::uint32_t> triangles, const std::uint8_t rgb[3]);

}  // namespace skelpipe
