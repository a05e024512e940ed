// An 8-bit RGB raster and the few drawing primitives the video frames need (rectangles, thick
// lines, scaled blits, a built-in 5x7 bitmap font), so that panels and charts are drawn straight
// into the frame buffer without a GUI toolkit. Coordinates are pixels, x to the right, y down,
// (0, 0) the top-left pixel; everything drawn is clipped to the image.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace usvs::sim {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

// Row-major, rows top to bottom, 3 bytes per pixel (what ffmpeg's rgb24 and PNG take).
struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;

  RgbImage() = default;
  RgbImage(int width, int height, Rgb fill = {});
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  // Throws std::out_of_range outside the image.
  Rgb at(int x, int y) const;
  // Ignored outside the image.
  void set(int x, int y, Rgb c) {
    if (!contains(x, y)) return;
    std::uint8_t* p = pixels.data() + (static_cast<std::size_t>(y) * width + x) * 3;
    p[0] = c.r, p[1] = c.g, p[2] = c.b;
  }
};

// The axis-aligned pixel rectangle [x, x + width) x [y, y + height).
struct PixelRect {
  int x = 0, y = 0, width = 0, height = 0;
  bool contains(int px, int py) const {
    return px >= x && py >= y && px < x + width && py < y + height;
  }
  int right() const { return x + width; }
  int bottom() const { return y + height; }
};

void fill_rect(RgbImage& image, const PixelRect& rect, Rgb color);
// color * alpha + pixel * (1 - alpha), alpha in [0, 1].
void blend_rect(RgbImage& image, const PixelRect& rect, Rgb color, double alpha);
// A one-pixel outline.
void draw_rect(RgbImage& image, const PixelRect& rect, Rgb color);
// A line from (x0, y0) to (x1, y1) (pixel centres at integer coordinates) drawn with a square
// brush of `thickness` pixels.
void draw_line(RgbImage& image, double x0, double y0, double x1, double y1, Rgb color,
               int thickness = 1);
// Copies `source` with its top-left corner at (x, y).
void blit(RgbImage& target, const RgbImage& source, int x, int y);
// Copies the columns [x_begin, x_end) of `source` to the same columns of `target` (same size).
void copy_columns(RgbImage& target, const RgbImage& source, int x_begin, int x_end);

// The built-in font: 5x7 glyphs in 6x10 cells (descenders below), `scale` times enlarged. It covers printable ASCII
// but for a few symbols (` ~ ^ { } \ & @ $ "), which are drawn as a box.
int text_width(const std::string& text, int scale = 1);
int text_height(int scale = 1);
// Draws `text` with the top-left of its first cell at (x, y); returns the x after the text.
int draw_text(RgbImage& image, int x, int y, const std::string& text, Rgb color, int scale = 1);

// Writes the image as an RGB PNG (sim/render/png_file.h); throws usvs::InputError naming the file.
void write_png(const std::string& path, const RgbImage& image);

}  // namespace usvs::sim
