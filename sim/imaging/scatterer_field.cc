#include "sim/imaging/scatterer_field.h"

#include "servo/floor_to_int.h"

namespace usvs::sim {
namespace {

constexpr int kTableBits = 13;  // 8192 complex lattice values: fits L1
constexpr std::uint32_t kTableMask = (1u << kTableBits) - 1;

// One lattice point's table index: a multiply-xorshift mix of the three coordinates and the
// seed. The mix takes i, then j, then k, so the eight corners of a cell share their i and (i, j)
// stages.
inline std::uint32_t hash_i(std::int32_t i, std::uint32_t seed) {
  const std::uint32_t h = seed ^ (static_cast<std::uint32_t>(i) * 0x8da6b343u);
  return (h ^ (h >> 15)) * 0x2c1b3c6du;
}
inline std::uint32_t hash_ij(std::uint32_t hi, std::int32_t j) {
  const std::uint32_t h = hi ^ (static_cast<std::uint32_t>(j) * 0xd8163841u);
  return (h ^ (h >> 12)) * 0x297a2d39u;
}
inline std::uint32_t hash_ijk(std::uint32_t hij, std::int32_t k) {
  std::uint32_t h = hij ^ (static_cast<std::uint32_t>(k) * 0xcb1ab31fu);
  h = (h ^ (h >> 15)) * 0x846ca68bu;
  return (h ^ (h >> 16)) & kTableMask;
}

}  // namespace

ScattererField::ScattererField(std::uint64_t seed, std::mt19937_64& rng)
    : seed_(static_cast<std::uint32_t>(seed ^ (seed >> 32)) * 0x9e3779b9u + 0x7f4a7c15u), lattice_(kTableMask + 1) {
  std::normal_distribution<float> normal(0.f, 1.f);
  for (LatticeValue& value : lattice_) value.re = normal(rng), value.im = normal(rng);
}

USVS_SPECKLE_CLONES void ScattererField::sample(const float* x, const float* y, const float* z, int count, float* re,
                                                float* im) const {
  // The eight corners' table indices (corner 4 dk + 2 dj + di) and each point's place in its cell.
  std::uint32_t index[8][kBatch];
  float u[kBatch], v[kBatch], w[kBatch];
  for (int t = 0; t < count; ++t) {
    const std::int32_t i = servo::floor_to_int(x[t]), j = servo::floor_to_int(y[t]), k = servo::floor_to_int(z[t]);
    u[t] = x[t] - static_cast<float>(i), v[t] = y[t] - static_cast<float>(j), w[t] = z[t] - static_cast<float>(k);
    const std::uint32_t h0 = hash_i(i, seed_), h1 = hash_i(i + 1, seed_);
    const std::uint32_t h00 = hash_ij(h0, j), h10 = hash_ij(h1, j), h01 = hash_ij(h0, j + 1), h11 = hash_ij(h1, j + 1);
    index[0][t] = hash_ijk(h00, k), index[1][t] = hash_ijk(h10, k);
    index[2][t] = hash_ijk(h01, k), index[3][t] = hash_ijk(h11, k);
    index[4][t] = hash_ijk(h00, k + 1), index[5][t] = hash_ijk(h10, k + 1);
    index[6][t] = hash_ijk(h01, k + 1), index[7][t] = hash_ijk(h11, k + 1);
  }
  float corner_re[8][kBatch], corner_im[8][kBatch];
  for (int a = 0; a < 8; ++a)
    for (int t = 0; t < count; ++t) {
      const LatticeValue& value = lattice_[index[a][t]];
      corner_re[a][t] = value.re, corner_im[a][t] = value.im;
    }
  for (int t = 0; t < count; ++t) {
    float r = 0, q = 0;
    for (int dk = 0; dk < 2; ++dk) {
      const float wk = dk ? w[t] : 1 - w[t];
      for (int dj = 0; dj < 2; ++dj) {
        const float wjk = wk * (dj ? v[t] : 1 - v[t]);
        const int a = 4 * dk + 2 * dj;
        r += wjk * ((1 - u[t]) * corner_re[a][t] + u[t] * corner_re[a + 1][t]);
        q += wjk * ((1 - u[t]) * corner_im[a][t] + u[t] * corner_im[a + 1][t]);
      }
    }
    re[t] = r, im[t] = q;
  }
}

}  // namespace usvs::sim
