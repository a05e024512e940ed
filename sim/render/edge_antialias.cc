#include "sim/render/edge_antialias.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace usvs::sim {

void antialias_edges(RgbImage& image) {
  const int w = image.width, h = image.height;
  if (w < 3 || h < 3) return;
  // Rec. 601 luma of the source, 0..1; the blend reads the source, never a blended pixel.
  std::vector<float> luma(static_cast<std::size_t>(w) * h);
  const std::vector<std::uint8_t> source = image.pixels;
  for (std::size_t i = 0; i < luma.size(); ++i)
    luma[i] = (0.299f * source[3 * i] + 0.587f * source[3 * i + 1] + 0.114f * source[3 * i + 2]) / 255.0f;
  const auto L = [&](int x, int y) { return luma[static_cast<std::size_t>(y) * w + x]; };

  for (int y = 1; y + 1 < h; ++y) {
    for (int x = 1; x + 1 < w; ++x) {
      const float m = L(x, y), n = L(x, y - 1), s = L(x, y + 1), e = L(x + 1, y), wl = L(x - 1, y);
      const float hi = std::max({m, n, s, e, wl}), lo = std::min({m, n, s, e, wl});
      const float range = hi - lo;
      if (range < std::max(static_cast<float>(kMinEdgeContrast), static_cast<float>(kRelativeEdgeContrast) * hi)) continue;
      const float ne = L(x + 1, y - 1), nw = L(x - 1, y - 1), se = L(x + 1, y + 1), sw = L(x - 1, y + 1);
      // Sub-pixel aliasing: how far the centre stands out of its ring (0 on a straight edge).
      const float ring = (2 * (n + s + e + wl) + ne + nw + se + sw) / 12.0f;
      const float stand_out = std::clamp(std::abs(ring - m) / range, 0.0f, 1.0f);
      const float smooth = stand_out * stand_out * (3 - 2 * stand_out);
      const float blend = 0.75f * smooth * smooth * 0.5f;  // at most 3/8
      if (blend <= 0) continue;
      // The edge runs along the axis with the smaller second difference; blend across it,
      // towards the side with the steeper step.
      const float across_vertical = std::abs(n + s - 2 * m) * 2 + std::abs(ne + se - 2 * e) + std::abs(nw + sw - 2 * wl);
      const float across_horizontal = std::abs(e + wl - 2 * m) * 2 + std::abs(ne + nw - 2 * n) + std::abs(se + sw - 2 * s);
      int dx = 0, dy = 0;
      if (across_vertical >= across_horizontal) {
        dy = std::abs(n - m) >= std::abs(s - m) ? -1 : 1;
      } else {
        dx = std::abs(wl - m) >= std::abs(e - m) ? -1 : 1;
      }
      const std::size_t here = (static_cast<std::size_t>(y) * w + x) * 3;
      const std::size_t there = (static_cast<std::size_t>(y + dy) * w + (x + dx)) * 3;
      for (int c = 0; c < 3; ++c) {
        const float mixed = (1 - blend) * source[here + c] + blend * source[there + c];
        image.pixels[here + c] = static_cast<std::uint8_t>(std::lround(mixed));
      }
    }
  }
}

}  // namespace usvs::sim
