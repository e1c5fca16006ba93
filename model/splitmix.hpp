// splitmix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators", OOPSLA
// 2014): the one small generator neurowalk derives seeds and cheap noise from. mix() is its output
// function, next() the generator (a Weyl sequence through mix).
#pragma once

#include <cstdint>

namespace nw::model::splitmix {

inline constexpr std::uint64_t kGolden = 0x9e3779b97f4a7c15ull;

inline std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

inline std::uint64_t next(std::uint64_t& state) { return mix(state += kGolden); }

}  // namespace nw::model::splitmix
