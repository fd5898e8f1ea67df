// The software rasteriser of the report's contact sheets (mesh/raster.h) and its PNG files
// (io/png.h): where a triangle lands, which one the z-buffer keeps, the two views' axes, the flat
// shade, paste clipping, and a well-formed PNG.
#include "skelpipe/mesh/raster.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "skelpipe/io/png.h"

namespace skelpipe {
namespace {

constexpr std::uint8_t kWhite = 255;
// The light of raster.h in view coordinates: upper left, towards the camera.
const Vec3 kLight = Vec3(-0.4, 0.6, 1.0) / std::sqrt(0.16 + 0.36 + 1.0);

// A 100 x 100 white image and the unit box: draw_mesh maps [0, 1] onto pixels [5, 95] (one scale
// for both axes, the box centred, 5% margin), x to the right, y up (pixel rows grow downwards).
constexpr int kSize = 100;
constexpr ViewBox kUnitBox{0, 1, 0, 1};
Image white() { return Image(kSize, kSize, kWhite); }

std::array<std::uint8_t, 3> pixel(Image& image, int x, int y) {
  const std::uint8_t* p = image.at(x, y);
  return {p[0], p[1], p[2]};
}
bool is_white(Image& image, int x, int y) { return pixel(image, x, y) == std::array<std::uint8_t, 3>{255, 255, 255}; }

// Pixels that are not the background, and their bounding box.
struct Coverage {
  int count = 0;
  int x0 = kSize, x1 = -1, y0 = kSize, y1 = -1;
};
Coverage coverage(Image& image) {
  Coverage c;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (!is_white(image, x, y)) {
        ++c.count;
        c.x0 = std::min(c.x0, x), c.x1 = std::max(c.x1, x);
        c.y0 = std::min(c.y0, y), c.y1 = std::max(c.y1, y);
      }
  return c;
}

// The axis-aligned square [lo, hi]^2 in the plane z (front view coordinates) as two triangles.
void square(std::vector<Vec3>& positions, std::vector<std::uint32_t>& triangles, double lo, double hi, double z) {
  const auto base = static_cast<std::uint32_t>(positions.size());
  positions.insert(positions.end(), {Vec3(lo, lo, z), Vec3(hi, lo, z), Vec3(hi, hi, z), Vec3(lo, hi, z)});
  triangles.insert(triangles.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
}

const std::uint8_t kGrey[3] = {200, 200, 200};
const std::uint8_t kRed[3] = {200, 0, 0};
const std::uint8_t kBlue[3] = {0, 0, 200};

TEST(ViewCoordinates, FrontKeepsTheAxesSideLooksAlongMinusX) {
  const Vec3 p(1, 2, 3);
  EXPECT_EQ(view_coordinates(View::front, p), Vec3(1, 2, 3));   // right x, up y, towards the camera z
  EXPECT_EQ(view_coordinates(View::side, p), Vec3(-3, 2, 1));   // right -z, up y, towards the camera x
}

TEST(ViewBox, HoldsEveryFinitePointOfTheView) {
  const std::vector<Vec3> a = {Vec3(1, 2, 3), Vec3(-1, 5, 0)};
  const std::vector<Vec3> b = {Vec3(0.5, -4, 7), Vec3(std::numeric_limits<double>::quiet_NaN(), 100, 100)};
  ViewBox box;
  bool empty = true;
  extend_view_box(View::front, a, box, empty);
  EXPECT_FALSE(empty);
  extend_view_box(View::front, b, box, empty);
  EXPECT_EQ(box.x0, -1);
  EXPECT_EQ(box.x1, 1);
  EXPECT_EQ(box.y0, -4);
  EXPECT_EQ(box.y1, 5);
  ViewBox side;
  bool side_empty = true;
  extend_view_box(View::side, a, side, side_empty);
  EXPECT_EQ(side.x0, -3);  // -z of (1, 2, 3)
  EXPECT_EQ(side.x1, 0);
}

TEST(ViewBox, StaysEmptyWithoutFinitePoints) {
  const std::vector<Vec3> none = {Vec3(std::numeric_limits<double>::infinity(), 0, 0)};
  ViewBox box;
  bool empty = true;
  extend_view_box(View::front, none, box, empty);
  EXPECT_TRUE(empty);
}

TEST(DrawMesh, SquareCoversThePixelsTheProjectionGives) {
  // [0.2, 0.8] maps to pixels 5 + 90 * [0.2, 0.8] = [23, 77]: the pixels whose centres are inside
  // are columns and rows 23 .. 76, 54 x 54 of them; no gap along the shared diagonal.
  Image image = white();
  std::vector<Vec3> p;
  std::vector<std::uint32_t> t;
  square(p, t, 0.2, 0.8, 0);
  draw_mesh(image, View::front, kUnitBox, p, t, kGrey);
  const Coverage c = coverage(image);
  EXPECT_EQ(c.count, 54 * 54);
  EXPECT_EQ(c.x0, 23);
  EXPECT_EQ(c.x1, 76);
  EXPECT_EQ(c.y0, 23);
  EXPECT_EQ(c.y1, 76);
}

TEST(DrawMesh, UpIsTheTopOfTheImageAndRightIsRight) {
  // A triangle in the box's upper left corner lands in the image's upper left quarter.
  Image image = white();
  const std::vector<Vec3> p = {Vec3(0, 1, 0), Vec3(0.4, 1, 0), Vec3(0, 0.6, 0)};
  const std::vector<std::uint32_t> t = {0, 1, 2};
  draw_mesh(image, View::front, kUnitBox, p, t, kGrey);
  const Coverage c = coverage(image);
  EXPECT_GT(c.count, 0);
  EXPECT_EQ(c.x0, 5);
  EXPECT_EQ(c.y0, 5);
  EXPECT_LE(c.x1, 41);  // 5 + 0.4 * 90
  EXPECT_LE(c.y1, 41);
}

TEST(DrawMesh, SideViewPutsMinusZOnTheRight) {
  // World points with z in [-1, 0] and y in [0, 1] are the side view's box [0, 1] x [0, 1]; the
  // half with z < -0.5 is its right half.
  Image image = white();
  const std::vector<Vec3> p = {Vec3(0, 0, -0.6), Vec3(0, 0, -0.9), Vec3(0, 0.3, -0.9)};
  const std::vector<std::uint32_t> t = {0, 1, 2};
  draw_mesh(image, View::side, kUnitBox, p, t, kGrey);
  const Coverage c = coverage(image);
  EXPECT_GT(c.count, 0);
  EXPECT_GE(c.x0, 5 + 54);   // -z = 0.6 -> pixel 59
  EXPECT_LE(c.x1, 5 + 81);   // -z = 0.9 -> pixel 86
  EXPECT_GE(c.y0, 95 - 27);  // y = 0.3 -> pixel 68: the bottom of the image
  // The same triangle in the front view is edge-on (all at x = 0): nothing.
  Image front = white();
  draw_mesh(front, View::front, kUnitBox, p, t, kGrey);
  EXPECT_EQ(coverage(front).count, 0);
}

TEST(DrawMesh, ZBufferKeepsTheNearerTriangleWhicheverComesFirst) {
  // Two overlapping squares in view coordinates: the near one facing the camera at depth 0.5,
  // the far one behind it (depth -0.2 .. -0.5) and tilted, so that the two shades differ. Drawn
  // in one call (as a contact sheet tile is), in either order, in both views (near: towards the
  // camera, +z in the front view, +x in the side view).
  for (View view : {View::front, View::side}) {
    for (bool near_first : {true, false}) {
      std::vector<Vec3> in_view;
      std::vector<std::uint32_t> near_t, far_t;
      square(in_view, near_t, 0.1, 0.6, 0.5);
      square(in_view, far_t, 0.4, 0.9, -0.5);
      in_view[4].z = -0.2;
      std::vector<Vec3> p;  // the world points with these view coordinates
      for (const Vec3& v : in_view) p.push_back(view == View::front ? v : Vec3(v.z, v.y, -v.x));
      for (std::size_t i = 0; i < p.size(); ++i) ASSERT_EQ(view_coordinates(view, p[i]), in_view[i]);
      Image near_only = white(), far_only = white(), both = white();
      draw_mesh(near_only, view, kUnitBox, p, near_t, kGrey);
      draw_mesh(far_only, view, kUnitBox, p, far_t, kGrey);
      std::vector<std::uint32_t> t = near_first ? near_t : far_t;
      const std::vector<std::uint32_t>& second = near_first ? far_t : near_t;
      t.insert(t.end(), second.begin(), second.end());
      draw_mesh(both, view, kUnitBox, p, t, kGrey);
      const std::string what = std::string(view == View::front ? "front" : "side") + (near_first ? ", near first" : ", far first");
      ASSERT_NE(pixel(near_only, 50, 50), pixel(far_only, 50, 50)) << what << ": the shades must differ for this test";
      // Every pixel of the near square is the near square's; the rest of the far one is the far one's.
      for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
          if (!is_white(near_only, x, y))
            ASSERT_EQ(pixel(both, x, y), pixel(near_only, x, y)) << what << ", pixel " << x << "," << y;
          else
            ASSERT_EQ(pixel(both, x, y), pixel(far_only, x, y)) << what << ", pixel " << x << "," << y;
        }
    }
  }
}

// rgb x (0.25 + 0.75 |n . light|), rounded.
std::array<std::uint8_t, 3> shaded(const std::uint8_t rgb[3], const Vec3& n) {
  const double shade = 0.25 + 0.75 * std::abs(glm::dot(glm::normalize(n), kLight));
  return {static_cast<std::uint8_t>(std::lround(rgb[0] * shade)), static_cast<std::uint8_t>(std::lround(rgb[1] * shade)),
          static_cast<std::uint8_t>(std::lround(rgb[2] * shade))};
}

TEST(DrawMesh, FlatShadeFollowsTheNormalAgainstTheLight) {
  const std::uint8_t colour[3] = {200, 100, 40};
  struct Case {
    const char* what;
    Vec3 normal;
    std::vector<Vec3> corners;
  };
  // Triangles around world (0.5, 0.5), each in the plane of its normal. (1, 0, 0.4) is at right
  // angles to the light: the darkest shade, 0.25.
  const std::vector<Case> cases = {
      {"facing the camera", Vec3(0, 0, 1), {Vec3(0.2, 0.2, 0), Vec3(0.8, 0.2, 0), Vec3(0.5, 0.8, 0)}},
      {"at right angles to the light", Vec3(1, 0, 0.4),
       {Vec3(0.45, 0.2, 0), Vec3(0.45, 0.8, 0), Vec3(0.45 + 0.4 * 0.5, 0.5, -0.5)}},
      {"tilted 60 degrees about x", Vec3(0, std::sin(M_PI / 3), std::cos(M_PI / 3)),
       {Vec3(0.2, 0.3, 0), Vec3(0.8, 0.3, 0), Vec3(0.5, 0.3 + 0.6 * std::cos(M_PI / 3), -0.6 * std::sin(M_PI / 3))}},
      {"towards the light", kLight, {}},
  };
  for (const Case& c : cases) {
    std::vector<Vec3> corners = c.corners;
    if (corners.empty()) {  // a triangle in the plane through (0.5, 0.5, 0) normal to `normal`
      const Vec3 n = glm::normalize(c.normal);
      const Vec3 u = glm::normalize(glm::cross(n, Vec3(0, 1, 0))), v = glm::cross(n, u);
      const Vec3 o(0.5, 0.5, 0);
      corners = {o + 0.3 * u - 0.3 * v, o - 0.3 * u - 0.3 * v, o + 0.35 * v};
    }
    const Vec3 n = glm::cross(corners[1] - corners[0], corners[2] - corners[0]);
    ASSERT_NEAR(std::abs(glm::dot(n, glm::normalize(c.normal))) / glm::length(n), 1.0, 1e-12)
        << c.what << ": the corners are not in the plane of the normal";
    Image image = white();
    const std::vector<std::uint32_t> t = {0, 1, 2};
    draw_mesh(image, View::front, kUnitBox, corners, t, colour);
    EXPECT_EQ(pixel(image, 50, 50), shaded(colour, c.normal)) << c.what;
    // Winding does not matter: |n . light|.
    Image flipped = white();
    const std::vector<std::uint32_t> back = {0, 2, 1};
    draw_mesh(flipped, View::front, kUnitBox, corners, back, colour);
    EXPECT_EQ(pixel(flipped, 50, 50), shaded(colour, c.normal)) << c.what << " (wound the other way)";
  }
}

TEST(DrawMesh, ShadeDoesNotDependOnTheTileScale) {
  // One tilted triangle drawn into a small and a large image: same shade (the normal is taken in
  // metres, not in pixels).
  const std::vector<Vec3> p = {Vec3(0.2, 0.3, 0), Vec3(0.8, 0.3, 0), Vec3(0.5, 0.8, -0.5)};
  const std::vector<std::uint32_t> t = {0, 1, 2};
  Image small(40, 40, kWhite), large(400, 400, kWhite);
  draw_mesh(small, View::front, kUnitBox, p, t, kGrey);
  draw_mesh(large, View::front, kUnitBox, p, t, kGrey);
  const Vec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
  EXPECT_EQ(pixel(small, 20, 20), shaded(kGrey, n));
  EXPECT_EQ(pixel(large, 200, 200), shaded(kGrey, n));
}

TEST(DrawMesh, KeepsTheImageWhereNothingIsDrawn) {
  Image image(10, 10, 7);
  const std::vector<Vec3> p = {Vec3(0, 0, 0), Vec3(0.3, 0, 0), Vec3(0, 0.3, 0)};
  const std::vector<std::uint32_t> t = {0, 1, 2};
  draw_mesh(image, View::front, kUnitBox, p, t, kGrey);
  int background = 0;
  for (std::uint8_t v : image.rgb) background += v == 7;
  EXPECT_GT(background, 80 * 3);
  EXPECT_LT(background, 100 * 3);
}

TEST(DrawMesh, TriangleLargerThanTheViewCoversEveryPixel) {
  // Corners far outside the image (1e12 pixels away) do not fit in an int.
  Image image = white();
  const std::vector<Vec3> p = {Vec3(-1e10, -1e10, 0), Vec3(1e10, -1e10, 0), Vec3(0, 1e10, 0)};
  const std::vector<std::uint32_t> t = {0, 1, 2};
  draw_mesh(image, View::front, kUnitBox, p, t, kGrey);
  EXPECT_EQ(coverage(image).count, kSize * kSize);
}

TEST(DrawMesh, TriangleBesideTheViewDrawsNothing) {
  Image image = white();
  const std::vector<Vec3> p = {Vec3(1e10, 0, 0), Vec3(2e10, 0, 0), Vec3(1e10, 1, 0),
                               Vec3(-2e10, 0, 0), Vec3(-1e10, 0, 0), Vec3(-1e10, 1, 0)};
  const std::vector<std::uint32_t> t = {0, 1, 2, 3, 4, 5};
  draw_mesh(image, View::front, kUnitBox, p, t, kGrey);
  EXPECT_EQ(coverage(image).count, 0);
}

TEST(DrawMesh, SkipsDegenerateAndNonFiniteTriangles) {
  Image image = white();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Vec3> p = {Vec3(0.2, 0.2, 0), Vec3(0.8, 0.2, 0), Vec3(0.5, 0.8, 0),
                               Vec3(nan, 0.5, 0), Vec3(0.5, 0.5, 0.1 * std::numeric_limits<double>::infinity())};
  // Zero area (a corner repeated), a NaN corner, an infinite corner.
  const std::vector<std::uint32_t> t = {0, 1, 1, 0, 1, 3, 0, 1, 4, 0, 0, 0};
  draw_mesh(image, View::front, kUnitBox, p, t, kGrey);
  EXPECT_EQ(coverage(image).count, 0);
}

TEST(DrawMesh, IsDeterministic) {
  std::vector<Vec3> p;
  std::vector<std::uint32_t> t;
  square(p, t, 0.13, 0.71, 0.2);
  square(p, t, 0.3, 0.9, -0.1);
  Image a = white(), b = white();
  draw_mesh(a, View::side, kUnitBox, p, t, kRed);
  draw_mesh(a, View::front, kUnitBox, p, t, kRed);
  draw_mesh(b, View::side, kUnitBox, p, t, kRed);
  draw_mesh(b, View::front, kUnitBox, p, t, kRed);
  EXPECT_EQ(a.rgb, b.rgb);
}

// An image whose pixel (x, y) is (x, y, tag).
Image numbered(int w, int h, std::uint8_t tag) {
  Image image(w, h, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = image.at(x, y);
      p[0] = static_cast<std::uint8_t>(x), p[1] = static_cast<std::uint8_t>(y), p[2] = tag;
    }
  return image;
}

TEST(ImagePaste, CopiesTheTileAtItsCorner) {
  Image sheet(8, 6, 0);
  sheet.paste(numbered(3, 2, 9), 4, 3);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 8; ++x) {
      const bool inside = x >= 4 && x < 7 && y >= 3 && y < 5;
      const std::array<std::uint8_t, 3> want =
          inside ? std::array<std::uint8_t, 3>{std::uint8_t(x - 4), std::uint8_t(y - 3), 9} : std::array<std::uint8_t, 3>{0, 0, 0};
      EXPECT_EQ(pixel(sheet, x, y), want) << x << "," << y;
    }
}

TEST(ImagePaste, ClipsToTheImageOnEverySide) {
  struct Case {
    int x, y;
  };
  for (Case c : {Case{-2, -1}, Case{6, 4}, Case{-3, 4}, Case{6, -1}, Case{-10, 0}, Case{0, 20}, Case{-1, -1}}) {
    Image sheet(8, 6, 0);
    sheet.paste(numbered(4, 3, 5), c.x, c.y);
    for (int y = 0; y < 6; ++y)
      for (int x = 0; x < 8; ++x) {
        const int tx = x - c.x, ty = y - c.y;
        const bool inside = tx >= 0 && tx < 4 && ty >= 0 && ty < 3;
        const std::array<std::uint8_t, 3> want =
            inside ? std::array<std::uint8_t, 3>{std::uint8_t(tx), std::uint8_t(ty), 5} : std::array<std::uint8_t, 3>{0, 0, 0};
        EXPECT_EQ(pixel(sheet, x, y), want) << "tile at " << c.x << "," << c.y << ", pixel " << x << "," << y;
      }
  }
}

// PNG (ISO/IEC 15948): signature, then chunks of length (big-endian), type, data, CRC-32 of
// type + data.
std::uint32_t big_endian(const std::string& s, std::size_t at) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(s[at])) << 24 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 1])) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 2])) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 3]));
}
std::uint32_t crc32(const std::string& s, std::size_t begin, std::size_t end) {
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = begin; i < end; ++i) {
    c ^= static_cast<unsigned char>(s[i]);
    for (int k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xffffffffu;
}

TEST(PngBytes, WritesAWellFormedRgbPng) {
  const auto png = io::png_bytes(numbered(37, 11, 3));
  ASSERT_TRUE(png) << png.error().message();
  const std::string& s = *png;
  ASSERT_GE(s.size(), 8u + 25u + 12u);
  EXPECT_EQ(s.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::vector<std::string> types;
  std::size_t at = 8;
  while (at + 12 <= s.size()) {
    const std::uint32_t length = big_endian(s, at);
    ASSERT_LE(at + 12 + length, s.size()) << "chunk " << types.size() << " runs past the end";
    types.push_back(s.substr(at + 4, 4));
    EXPECT_EQ(big_endian(s, at + 8 + length), crc32(s, at + 4, at + 8 + length)) << types.back() << " CRC";
    if (types.back() == "IHDR") {
      ASSERT_EQ(length, 13u);
      EXPECT_EQ(big_endian(s, at + 8), 37u);   // width
      EXPECT_EQ(big_endian(s, at + 12), 11u);  // height
      EXPECT_EQ(s[at + 16], 8);                // bit depth
      EXPECT_EQ(s[at + 17], 2);                // colour type: RGB
    }
    at += 12 + length;
  }
  EXPECT_EQ(at, s.size());
  ASSERT_GE(types.size(), 3u);
  EXPECT_EQ(types.front(), "IHDR");
  EXPECT_EQ(types.back(), "IEND");
  EXPECT_NE(std::find(types.begin(), types.end(), "IDAT"), types.end());
}

TEST(PngBytes, RefusesAnEmptyImage) {
  EXPECT_FALSE(io::png_bytes(Image()));
  EXPECT_FALSE(io::png_bytes(Image(0, 5, 0)));
}

}  // namespace
}  // namespace skelpipe
