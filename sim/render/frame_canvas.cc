#include "sim/render/frame_canvas.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "sim/render/png_file.h"

namespace usvs::sim {
namespace {

constexpr int kGlyphWidth = 5, kGlyphHeight = 7, kCellWidth = 6, kCellHeight = 10;

struct Glyph {
  char c;
  std::array<const char*, kGlyphHeight> rows;
  bool descender = false;  // drawn two rows lower: g j p q y hang below the baseline
};

// '#' is ink. A cell is 6 x 10: a blank row, 7 glyph rows, 2 rows for descenders.
constexpr Glyph kFont[] = {
    {' ', {".....", ".....", ".....", ".....", ".....", ".....", "....."}},
    {'0', {".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###."}},
    {'1', {"..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###."}},
    {'2', {".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"}},
    {'3', {"#####", "...#.", "..#..", "...#.", "....#", "#...#", ".###."}},
    {'4', {"...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."}},
    {'5', {"#####", "#....", "####.", "....#", "....#", "#...#", ".###."}},
    {'6', {"..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###."}},
    {'7', {"#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#..."}},
    {'8', {".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###."}},
    {'9', {".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##.."}},
    {'A', {".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"}},
    {'B', {"####.", "#...#", "#...#", "####.", "#...#", "#...#", "####."}},
    {'C', {".###.", "#...#", "#....", "#....", "#....", "#...#", ".###."}},
    {'D', {"###..", "#..#.", "#...#", "#...#", "#...#", "#..#.", "###.."}},
    {'E', {"#####", "#....", "#....", "####.", "#....", "#....", "#####"}},
    {'F', {"#####", "#....", "#....", "####.", "#....", "#....", "#...."}},
    {'G', {".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####"}},
    {'H', {"#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"}},
    {'I', {".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."}},
    {'J', {"..###", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."}},
    {'K', {"#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#"}},
    {'L', {"#....", "#....", "#....", "#....", "#....", "#....", "#####"}},
    {'M', {"#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#"}},
    {'N', {"#...#", "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#"}},
    {'O', {".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."}},
    {'P', {"####.", "#...#", "#...#", "####.", "#....", "#....", "#...."}},
    {'Q', {".###.", "#...#", "#...#", "#...#", "#.#.#", "#..#.", ".##.#"}},
    {'R', {"####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#"}},
    {'S', {".####", "#....", "#....", ".###.", "....#", "....#", "####."}},
    {'T', {"#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."}},
    {'U', {"#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."}},
    {'V', {"#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#.."}},
    {'W', {"#...#", "#...#", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#."}},
    {'X', {"#...#", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", "#...#"}},
    {'Y', {"#...#", "#...#", ".#.#.", "..#..", "..#..", "..#..", "..#.."}},
    {'Z', {"#####", "....#", "...#.", "..#..", ".#...", "#....", "#####"}},
    {'a', {".....", ".....", ".###.", "....#", ".####", "#...#", ".####"}},
    {'b', {"#....", "#....", "#.##.", "##..#", "#...#", "#...#", "####."}},
    {'c', {".....", ".....", ".###.", "#....", "#....", "#...#", ".###."}},
    {'d', {"....#", "....#", ".##.#", "#..##", "#...#", "#...#", ".####"}},
    {'e', {".....", ".....", ".###.", "#...#", "#####", "#....", ".###."}},
    {'f', {"..##.", ".#..#", ".#...", "###..", ".#...", ".#...", ".#..."}},
    {'g', {".####", "#...#", "#...#", "#...#", ".####", "....#", ".###."}, true},
    {'h', {"#....", "#....", "#.##.", "##..#", "#...#", "#...#", "#...#"}},
    {'i', {"..#..", ".....", ".##..", "..#..", "..#..", "..#..", ".###."}},
    {'j', {"...#.", ".....", "..##.", "...#.", "...#.", "#..#.", ".##.."}},
    {'k', {"#....", "#....", "#..#.", "#.#..", "##...", "#.#..", "#..#."}},
    {'l', {".##..", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."}},
    {'m', {".....", ".....", "##.#.", "#.#.#", "#.#.#", "#...#", "#...#"}},
    {'n', {".....", ".....", "#.##.", "##..#", "#...#", "#...#", "#...#"}},
    {'o', {".....", ".....", ".###.", "#...#", "#...#", "#...#", ".###."}},
    {'p', {"####.", "#...#", "#...#", "#...#", "####.", "#....", "#...."}, true},
    {'q', {".####", "#...#", "#...#", "#...#", ".####", "....#", "....#"}, true},
    {'r', {".....", ".....", "#.##.", "##..#", "#....", "#....", "#...."}},
    {'s', {".....", ".....", ".###.", "#....", ".###.", "....#", "####."}},
    {'t', {".#...", ".#...", "###..", ".#...", ".#...", ".#..#", "..##."}},
    {'u', {".....", ".....", "#...#", "#...#", "#...#", "#..##", ".##.#"}},
    {'v', {".....", ".....", "#...#", "#...#", "#...#", ".#.#.", "..#.."}},
    {'w', {".....", ".....", "#...#", "#...#", "#.#.#", "#.#.#", ".#.#."}},
    {'x', {".....", ".....", "#...#", ".#.#.", "..#..", ".#.#.", "#...#"}},
    {'y', {"#...#", "#...#", "#...#", "#...#", ".####", "....#", ".###."}, true},
    {'z', {".....", ".....", "#####", "...#.", "..#..", ".#...", "#####"}},
    {'.', {".....", ".....", ".....", ".....", ".....", ".##..", ".##.."}},
    {',', {".....", ".....", ".....", ".##..", ".##..", "..#..", ".#..."}, true},
    {':', {".....", ".##..", ".##..", ".....", ".##..", ".##..", "....."}},
    {';', {".##..", ".##..", ".....", ".##..", ".##..", "..#..", ".#..."}, true},
    {'-', {".....", ".....", ".....", "#####", ".....", ".....", "....."}},
    {'+', {".....", "..#..", "..#..", "#####", "..#..", "..#..", "....."}},
    {'=', {".....", ".....", "#####", ".....", "#####", ".....", "....."}},
    {'_', {".....", ".....", ".....", ".....", ".....", ".....", "#####"}},
    {'/', {".....", "....#", "...#.", "..#..", ".#...", "#....", "....."}},
    {'(', {"...#.", "..#..", ".#...", ".#...", ".#...", "..#..", "...#."}},
    {')', {".#...", "..#..", "...#.", "...#.", "...#.", "..#..", ".#..."}},
    {'[', {".###.", ".#...", ".#...", ".#...", ".#...", ".#...", ".###."}},
    {']', {".###.", "...#.", "...#.", "...#.", "...#.", "...#.", ".###."}},
    {'%', {"##...", "##..#", "...#.", "..#..", ".#...", "#..##", "...##"}},
    {'*', {".....", "..#..", "#.#.#", ".###.", "#.#.#", "..#..", "....."}},
    {'\'', {"..#..", "..#..", ".#...", ".....", ".....", ".....", "....."}},
    {'<', {"...#.", "..#..", ".#...", "#....", ".#...", "..#..", "...#."}},
    {'>', {".#...", "..#..", "...#.", "....#", "...#.", "..#..", ".#..."}},
    {'|', {"..#..", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."}},
    {'!', {"..#..", "..#..", "..#..", "..#..", "..#..", ".....", "..#.."}},
    {'?', {".###.", "#...#", "....#", "...#.", "..#..", ".....", "..#.."}},
    {'#', {".#.#.", ".#.#.", "#####", ".#.#.", "#####", ".#.#.", ".#.#."}},
};

constexpr Glyph kBox = {'?', {"#####", "#...#", "#...#", "#...#", "#...#", "#...#", "#####"}};

const Glyph& glyph(char c) {
  static const std::array<const Glyph*, 128> table = [] {
    std::array<const Glyph*, 128> t{};
    t.fill(&kBox);
    for (const Glyph& g : kFont) t[static_cast<unsigned char>(g.c)] = &g;
    return t;
  }();
  const auto u = static_cast<unsigned char>(c);
  return u < 128 ? *table[u] : kBox;
}

// The rectangle clipped to the image.
PixelRect clip(const RgbImage& image, const PixelRect& r) {
  const int x0 = std::max(0, r.x), y0 = std::max(0, r.y);
  const int x1 = std::min(image.width, r.right()), y1 = std::min(image.height, r.bottom());
  return {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
}

}  // namespace

RgbImage::RgbImage(int w, int h, Rgb fill) : width(w), height(h) {
  if (w < 0 || h < 0) throw std::invalid_argument("RgbImage: negative size");
  pixels.resize(static_cast<std::size_t>(w) * h * 3);
  for (std::size_t i = 0; i < pixels.size(); i += 3) {
    pixels[i] = fill.r, pixels[i + 1] = fill.g, pixels[i + 2] = fill.b;
  }
}

Rgb RgbImage::at(int x, int y) const {
  if (!contains(x, y)) {
    throw std::out_of_range("RgbImage::at(" + std::to_string(x) + ", " + std::to_string(y) +
                            ") outside " + std::to_string(width) + "x" + std::to_string(height));
  }
  const std::uint8_t* p = pixels.data() + (static_cast<std::size_t>(y) * width + x) * 3;
  return {p[0], p[1], p[2]};
}

void fill_rect(RgbImage& image, const PixelRect& rect, Rgb color) {
  const PixelRect r = clip(image, rect);
  for (int y = r.y; y < r.bottom(); ++y)
    for (int x = r.x; x < r.right(); ++x) image.set(x, y, color);
}

void blend_rect(RgbImage& image, const PixelRect& rect, Rgb color, double alpha) {
  const PixelRect r = clip(image, rect);
  const double a = std::clamp(alpha, 0.0, 1.0);
  auto mix = [a](std::uint8_t c, std::uint8_t p) {
    return static_cast<std::uint8_t>(std::lround(a * c + (1 - a) * p));
  };
  for (int y = r.y; y < r.bottom(); ++y) {
    std::uint8_t* p = image.pixels.data() + (static_cast<std::size_t>(y) * image.width + r.x) * 3;
    for (int x = r.x; x < r.right(); ++x, p += 3) {
      p[0] = mix(color.r, p[0]), p[1] = mix(color.g, p[1]), p[2] = mix(color.b, p[2]);
    }
  }
}

void draw_rect(RgbImage& image, const PixelRect& r, Rgb color) {
  if (r.width <= 0 || r.height <= 0) return;
  fill_rect(image, {r.x, r.y, r.width, 1}, color);
  fill_rect(image, {r.x, r.bottom() - 1, r.width, 1}, color);
  fill_rect(image, {r.x, r.y, 1, r.height}, color);
  fill_rect(image, {r.right() - 1, r.y, 1, r.height}, color);
}

void draw_line(RgbImage& image, double x0, double y0, double x1, double y1, Rgb color,
               int thickness) {
  if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1)) return;
  const int t = std::max(1, thickness);
  const int lo = -(t - 1) / 2;  // brush offsets lo .. lo + t - 1
  // Lines far outside the image: clip the parameter range to a margin around it first, so that a
  // wild coordinate costs nothing.
  const double margin = t + 2.0;
  double a = 0, b = 1;
  const double dx = x1 - x0, dy = y1 - y0;
  auto clip_axis = [&](double p, double d, double low, double high) {
    if (d == 0) return p >= low && p <= high;
    double ta = (low - p) / d, tb = (high - p) / d;
    if (ta > tb) std::swap(ta, tb);
    a = std::max(a, ta), b = std::min(b, tb);
    return a <= b;
  };
  if (!clip_axis(x0, dx, -margin, image.width + margin)) return;
  if (!clip_axis(y0, dy, -margin, image.height + margin)) return;
  const double sx = x0 + a * dx, sy = y0 + a * dy, ex = x0 + b * dx, ey = y0 + b * dy;
  const int steps = static_cast<int>(std::ceil(std::max(std::abs(ex - sx), std::abs(ey - sy))));
  for (int k = 0; k <= steps; ++k) {
    const double s = steps == 0 ? 0.0 : static_cast<double>(k) / steps;
    const int px = static_cast<int>(std::lround(sx + s * (ex - sx)));
    const int py = static_cast<int>(std::lround(sy + s * (ey - sy)));
    for (int oy = lo; oy < lo + t; ++oy)
      for (int ox = lo; ox < lo + t; ++ox) image.set(px + ox, py + oy, color);
  }
}

void blit(RgbImage& target, const RgbImage& source, int x, int y) {
  const PixelRect r = clip(target, {x, y, source.width, source.height});
  for (int row = r.y; row < r.bottom(); ++row) {
    const std::uint8_t* from =
        source.pixels.data() + (static_cast<std::size_t>(row - y) * source.width + (r.x - x)) * 3;
    std::uint8_t* to = target.pixels.data() + (static_cast<std::size_t>(row) * target.width + r.x) * 3;
    std::copy(from, from + static_cast<std::size_t>(r.width) * 3, to);
  }
}

void copy_columns(RgbImage& target, const RgbImage& source, int x_begin, int x_end) {
  if (target.width != source.width || target.height != source.height) {
    throw std::invalid_argument("copy_columns: images of different sizes");
  }
  const int x0 = std::clamp(x_begin, 0, target.width), x1 = std::clamp(x_end, 0, target.width);
  if (x1 <= x0) return;
  for (int row = 0; row < target.height; ++row) {
    const std::size_t offset = (static_cast<std::size_t>(row) * target.width + x0) * 3;
    std::copy(source.pixels.begin() + offset,
              source.pixels.begin() + offset + static_cast<std::size_t>(x1 - x0) * 3,
              target.pixels.begin() + offset);
  }
}

int text_width(const std::string& text, int scale) {
  return static_cast<int>(text.size()) * kCellWidth * std::max(1, scale);
}

int text_height(int scale) { return kCellHeight * std::max(1, scale); }

int draw_text(RgbImage& image, int x, int y, const std::string& text, Rgb color, int scale) {
  const int s = std::max(1, scale);
  for (char c : text) {
    const Glyph& g = glyph(c);
    const int top = g.descender ? 3 : 1;
    for (int gy = 0; gy < kGlyphHeight; ++gy)
      for (int gx = 0; gx < kGlyphWidth; ++gx)
        if (g.rows[gy][gx] == '#') fill_rect(image, {x + gx * s, y + (gy + top) * s, s, s}, color);
    x += kCellWidth * s;
  }
  return x;
}

void write_png(const std::string& path, const RgbImage& image) {
  write_png(path, image.width, image.height, 3, image.pixels);
}

}  // namespace usvs::sim
