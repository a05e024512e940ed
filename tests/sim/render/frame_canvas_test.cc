#include "sim/render/frame_canvas.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

namespace usvs::sim {
namespace {

constexpr Rgb kBlack{0, 0, 0}, kWhite{255, 255, 255}, kRed{255, 0, 0};

int count(const RgbImage& image, Rgb color) {
  int n = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) n += image.at(x, y) == color;
  return n;
}

TEST(FrameCanvas, ImageIsFilledAndBoundsChecked) {
  const RgbImage image(7, 5, {1, 2, 3});
  EXPECT_EQ(image.pixels.size(), 7u * 5u * 3u);
  EXPECT_EQ(image.at(6, 4), (Rgb{1, 2, 3}));
  EXPECT_THROW(image.at(7, 0), std::out_of_range);
  EXPECT_THROW(image.at(0, -1), std::out_of_range);
  RgbImage copy = image;
  copy.set(-1, 2, kRed);  // ignored
  copy.set(100, 2, kRed);
  EXPECT_EQ(count(copy, kRed), 0);
  copy.set(3, 2, kRed);
  EXPECT_EQ(copy.at(3, 2), kRed);
  // Row-major, rows top to bottom, RGB.
  EXPECT_EQ(copy.pixels[(2 * 7 + 3) * 3], 255);
}

TEST(FrameCanvas, RectanglesAreClipped) {
  RgbImage image(10, 10);
  fill_rect(image, {-5, -5, 8, 7}, kWhite);  // covers x in [0, 3), y in [0, 2)
  EXPECT_EQ(count(image, kWhite), 6);
  fill_rect(image, {8, 8, 100, 100}, kRed);
  EXPECT_EQ(count(image, kRed), 4);
  RgbImage grey(4, 4, {100, 100, 100});
  blend_rect(grey, {0, 0, 2, 4}, {200, 0, 0}, 0.5);
  EXPECT_EQ(grey.at(0, 0), (Rgb{150, 50, 50}));
  EXPECT_EQ(grey.at(3, 3), (Rgb{100, 100, 100}));
  RgbImage outline(6, 5);
  draw_rect(outline, {0, 0, 6, 5}, kWhite);
  EXPECT_EQ(count(outline, kWhite), 2 * 6 + 2 * 3);
  EXPECT_EQ(outline.at(2, 2), kBlack);
}

TEST(FrameCanvas, LinesCoverTheirEndpointsWithTheirThickness) {
  RgbImage image(20, 20);
  draw_line(image, 2, 5, 12, 5, kWhite);
  EXPECT_EQ(count(image, kWhite), 11);
  EXPECT_EQ(image.at(2, 5), kWhite);
  EXPECT_EQ(image.at(12, 5), kWhite);
  RgbImage thick(20, 20);
  draw_line(thick, 2, 2, 2, 12, kWhite, 3);  // the square brush: 3 x (11 + 2)
  EXPECT_EQ(count(thick, kWhite), 39);
  EXPECT_EQ(thick.at(1, 7), kWhite);
  EXPECT_EQ(thick.at(3, 7), kWhite);
  RgbImage diagonal(20, 20);
  draw_line(diagonal, 0, 0, 19, 19, kWhite);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(diagonal.at(i, i), kWhite);
}

TEST(FrameCanvas, WildLinesAreClippedCheaply) {
  RgbImage image(10, 10);
  draw_line(image, -1e12, 5, 1e12, 5, kWhite);  // crosses the image: only its part inside
  EXPECT_EQ(count(image, kWhite), 10);
  RgbImage outside(10, 10);
  draw_line(outside, -1e9, -1e9, -1e9 + 1, -1e9, kWhite);
  draw_line(outside, std::nan(""), 0, 5, 5, kWhite);
  EXPECT_EQ(count(outside, kWhite), 0);
}

TEST(FrameCanvas, BlitAndColumnCopyPlacePixels) {
  RgbImage target(6, 4);
  const RgbImage source(3, 3, kRed);
  blit(target, source, 4, 2);  // only its 2 x 2 top-left part fits
  EXPECT_EQ(count(target, kRed), 4);
  EXPECT_EQ(target.at(5, 3), kRed);
  EXPECT_EQ(target.at(3, 3), kBlack);
  RgbImage a(5, 3, kBlack);
  const RgbImage b(5, 3, kWhite);
  copy_columns(a, b, 1, 3);
  EXPECT_EQ(count(a, kWhite), 6);
  EXPECT_EQ(a.at(0, 1), kBlack);
  EXPECT_EQ(a.at(2, 1), kWhite);
  EXPECT_THROW(copy_columns(a, RgbImage(4, 3), 0, 1), std::invalid_argument);
}

TEST(FrameCanvas, TextUsesDistinctGlyphsInFixedCells) {
  EXPECT_EQ(text_width("abc", 1), 18);
  EXPECT_EQ(text_width("abc", 2), 36);
  EXPECT_EQ(text_height(2), 20);
  // Every letter, digit and the punctuation the frames use has its own glyph, none the
  // fallback box.
  const std::string covered =
      "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz.,:;-+=_/()[]%*'<>|!?#";
  std::set<std::string> seen;
  RgbImage box(6, 10);
  draw_text(box, 0, 0, "~", kWhite);
  for (char c : covered) {
    RgbImage cell(6, 10);
    const int end = draw_text(cell, 0, 0, std::string(1, c), kWhite);
    EXPECT_EQ(end, 6);
    EXPECT_GT(count(cell, kWhite), 0) << c;
    EXPECT_NE(cell.pixels, box.pixels) << c;
    EXPECT_TRUE(seen.insert(std::string(cell.pixels.begin(), cell.pixels.end())).second) << "glyph of '" << c << "' repeats another";
    // Ink stays in the glyph box: a blank row above, a blank column right, and the two bottom
    // rows for descenders only.
    const bool descender = std::string("gpqy,;").find(c) != std::string::npos;
    for (int x = 0; x < 6; ++x) {
      EXPECT_EQ(cell.at(x, 0), kBlack) << c;
      if (!descender) {
        EXPECT_EQ(cell.at(x, 9), kBlack) << c;
      }
    }
    for (int y = 0; y < 10; ++y) EXPECT_EQ(cell.at(5, y), kBlack) << c;
  }
  RgbImage big(12, 20);
  draw_text(big, 0, 0, "1", kWhite, 2);
  RgbImage small(6, 10);
  draw_text(small, 0, 0, "1", kWhite, 1);
  EXPECT_EQ(count(big, kWhite), 4 * count(small, kWhite));
}

TEST(FrameCanvas, WritesAnRgbPng) {
  const std::string path = testing::TempDir() + "/frame_canvas_test.png";
  RgbImage image(8, 6, {10, 20, 30});
  write_png(path, image);
  std::ifstream in(path, std::ios::binary);
  char signature[8] = {};
  in.read(signature, 8);
  EXPECT_EQ(std::string(signature + 1, 3), "PNG");
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace usvs::sim
