// PNG output (libpng): grey or RGB 8-bit images, rows top to bottom.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "servo/binary_image.h"

namespace usvs::sim {

// Writes width x height pixels of `channels` (1 grey, 3 RGB) bytes each. Throws usvs::InputError
// naming the file when it cannot be written.
void write_png(const std::string& path, int width, int height, int channels,
               const std::vector<std::uint8_t>& pixels);

// The binary image as black background, white section.
void write_png(const std::string& path, const servo::BinaryImage& image);

}  // namespace usvs::sim
