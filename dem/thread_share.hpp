// The contiguous share of `count` items that thread t of a team of nt takes (SiloSystem's step,
// the neighbour list's rebuild): [count t / nt, count (t + 1) / nt), in thread order, so the
// shares concatenated are the serial order.
#pragma once

#include <cstddef>
#include <utility>

namespace silo::dem {

inline std::pair<std::size_t, std::size_t> thread_share(std::size_t count, int t, int nt) {
  const auto T = static_cast<std::size_t>(nt), k = static_cast<std::size_t>(t);
  return {count * k / T, count * (k + 1) / T};
}

}  // namespace silo::dem
