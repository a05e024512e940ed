// Seed derivation: every random stream of usvs (a trial's seed, its start draws, an episode's
// target draw) comes from one seed through splitmix64, so that streams stay apart and any split
// of the work over threads and shards gives the same numbers.
#pragma once

#include <cstdint>

namespace usvs::bench {

// The golden-ratio increment of splitmix64.
constexpr std::uint64_t kSplitmixGamma = 0x9e3779b97f4a7c15ull;

// splitmix64 (Steele, Lea, Flood 2014): one step of the generator from state x.
std::uint64_t splitmix64(std::uint64_t x);

}  // namespace usvs::bench
