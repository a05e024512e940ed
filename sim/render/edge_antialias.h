// Anti-aliasing after the fact, on the CPU: the luminance-edge blend of FXAA (Lottes, "FXAA",
// NVIDIA white paper, 2009; its sub-pixel pass, without the edge-end search). It replaces the
// GPU's multisampling for software rendering: Mesa's llvmpipe shades every sample of a 4x
// multisampled buffer, which measured 10 s of CPU for the 280 frames of a 960x540 episode video
// against ~0.6 s for this pass, with visibly the same smoothing of the jagged edges.
#pragma once

#include "sim/render/frame_canvas.h"

namespace usvs::sim {

// Smooths the staircase along luminance edges of `image`, in place: every pixel whose 3x3
// neighbourhood has a luminance range above max(kMinEdgeContrast, kRelativeEdgeContrast * max)
// is blended towards the neighbour across its edge (horizontal or vertical, whichever its
// second differences say), by up to 3/8 where a one-pixel step is sharpest. Flat regions and
// soft gradients are untouched; a straight edge between two flat regions is blended by 2.5 %
// of its step on the pixels beside it (as FXAA does), a staircase and an isolated pixel by more.
void antialias_edges(RgbImage& image);

constexpr double kMinEdgeContrast = 1.0 / 24;       // of full luminance: below this, no edge
constexpr double kRelativeEdgeContrast = 1.0 / 8;   // of the neighbourhood's brightest luminance

}  // namespace usvs::sim
