// Orthographic z-buffered flat-shaded triangles (mesh/raster.h).
#include "skelpipe/mesh/raster.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

namespace skelpipe {

Image::Image(int w, int h, std::uint8_t grey)
    : width(w), height(h), rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, grey) {}

void Image::paste(const Image& tile, int x, int y) {
  for (int ty = 0; ty < tile.height; ++ty) {
    const int iy = y + ty;
    if (iy < 0 || iy >= height) continue;
    for (int tx = 0; tx < tile.width; ++tx) {
      const int ix = x + tx;
      if (ix < 0 || ix >= width) continue;
      const std::uint8_t* src = &tile.rgb[(static_cast<std::size_t>(ty) * static_cast<std::size_t>(tile.width) +
                                           static_cast<std::size_t>(tx)) * 3];
      std::copy(src, src + 3, at(ix, iy));
    }
  }
}

Vec3 view_coordinates(View view, const Vec3& p) {
  return view == View::front ? Vec3(p.x, p.y, p.z) : Vec3(-p.z, p.y, p.x);
}

void extend_view_box(View view, std::span<const Vec3> positions, ViewBox& box, bool& empty) {
  for (const Vec3& p : positions) {
    const Vec3 v = view_coordinates(view, p);
    if (!std::isfinite(v.x) || !std::isfinite(v.y)) continue;
    if (empty) {
      box = {v.x, v.x, v.y, v.y};
      empty = false;
    }
    box.x0 = std::min(box.x0, v.x), box.x1 = std::max(box.x1, v.x);
    box.y0 = std::min(box.y0, v.y), box.y1 = std::max(box.y1, v.y);
  }
}

void draw_mesh(Image& image, View view, const ViewBox& box, std::span<const Vec3> positions,
               std::span<const std::uint32_t> triangles, const std::uint8_t rgb[3]) {
  const int W = image.width, H = image.height;
  if (W <= 0 || H <= 0) return;
  // One scale for both axes, the box centred, a 5% margin.
  const double bw = std::max(box.x1 - box.x0, 1e-12), bh = std::max(box.y1 - box.y0, 1e-12);
  const double scale = 0.9 * std::min(W / bw, H / bh);
  const double cx = 0.5 * (box.x0 + box.x1), cy = 0.5 * (box.y0 + box.y1);
  auto to_pixel = [&](const Vec3& p) {
    const Vec3 v = view_coordinates(view, p);
    return Vec3(0.5 * W + (v.x - cx) * scale, 0.5 * H - (v.y - cy) * scale, v.z);
  };
  std::vector<double> depth(static_cast<std::size_t>(W) * static_cast<std::size_t>(H),
                            -std::numeric_limits<double>::infinity());
  const Vec3 light = glm::normalize(Vec3(-0.4, 0.6, 1.0));  // view space: upper left, towards the camera
  for (std::size_t t = 0; t + 2 < triangles.size(); t += 3) {
    const Vec3 a = to_pixel(positions[triangles[t]]), b = to_pixel(positions[triangles[t + 1]]),
               c = to_pixel(positions[triangles[t + 2]]);
    // Shading from the view-space normal (pixel y points down: flip it back).
    const Vec3 va(a.x, -a.y, a.z), vb(b.x, -b.y, b.z), vc(c.x, -c.y, c.z);
    const Vec3 n = glm::cross(vb - va, vc - va);
    const double len = glm::length(n);
    if (!(len > 0) || !std::isfinite(len)) continue;
    const double shade = 0.25 + 0.75 * std::abs(glm::dot(n / len, light));
    std::uint8_t colour[3];
    for (int k = 0; k < 3; ++k) colour[k] = static_cast<std::uint8_t>(std::lround(rgb[k] * shade));
    // Barycentric fill over the bounding box; area from the 2D cross product.
    const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (area == 0) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x, b.x, c.x}))));
    const int x1 = std::min(W - 1, static_cast<int>(std::ceil(std::max({a.x, b.x, c.x}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y, b.y, c.y}))));
    const int y1 = std::min(H - 1, static_cast<int>(std::ceil(std::max({a.y, b.y, c.y}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = ((b.x - px) * (c.y - py) - (b.y - py) * (c.x - px)) / area;
        const double w1 = ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) / area;
        const double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const double z = w0 * a.z + w1 * b.z + w2 * c.z;
        double& d = depth[static_cast<std::size_t>(y) * static_cast<std::size_t>(W) + static_cast<std::size_t>(x)];
        if (z <= d) continue;
        d = z;
        std::copy(colour, colour + 3, image.at(x, y));
      }
  }
}

}  // namespace skelpipe
