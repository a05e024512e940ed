// The B-mode speckle's scatterer field (sim/imaging/README.md, "B-mode"): a complex Gaussian value
// at every point of an integer lattice, drawn from a table of 8192 by a hash of the lattice point
// and the seed (no period inside any probe's reach: 2^32 lattice cells per axis), and trilinear in
// between. Fixed in the object frame, so the speckle moves with the tissue and decorrelates as
// the image plane leaves it, as the random scatterers of a convolution-based B-mode simulator do;
// the table keeps any volume's field the size of L1.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

// The field's and the speckle's inner loops are compiled twice, for AVX2 and for the baseline
// x86-64 (SSE2), and the loader picks the one the CPU runs (GCC's function multiversioning).
// Baseline SSE2 has no packed 32-bit multiply, so the lattice hashes run one lane at a time; with
// AVX2 eight (the in-tissue frame's speckle 8.0 -> 4.4 ms, bench/perf/README.md). FMA is left out
// on purpose, and usvs_imaging is built with -ffp-contract=off (CMakeLists.txt) so that no flag
// can bring it back: no product is contracted, both versions round every operation alike and
// give the same image, bit for bit, on any x86-64.
// (Only where GCC's ifunc resolvers exist, glibc on Linux; a sanitizer build checks the baseline.)
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__linux__) && defined(__GLIBC__) && \
    !defined(__SANITIZE_ADDRESS__)
#define USVS_SPECKLE_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define USVS_SPECKLE_CLONES
#endif

namespace usvs::sim {

class ScattererField {
 public:
  static constexpr int kBatch = 64;

  // Draws the table's values from `rng` (two normal draws each, real then imaginary part); `seed`
  // picks the hash.
  ScattererField(std::uint64_t seed, std::mt19937_64& rng);

  // The field at `count` <= kBatch points (x[t], y[t], z[t]) (object frame, lattice units): the
  // lattice values at the eight corners of each point's cell, trilinearly. Branch-free over the
  // batch (every point's corners hashed, none cached from its neighbour), so the compiler
  // vectorises the hashing and the interpolation, and the lattice loads overlap.
  void sample(const float* x, const float* y, const float* z, int count, float* re, float* im) const;

 private:
  // One value's parts side by side: a lookup is one cache line.
  struct LatticeValue {
    float re, im;
  };
  std::uint32_t seed_;
  std::vector<LatticeValue> lattice_;
};

}  // namespace usvs::sim
