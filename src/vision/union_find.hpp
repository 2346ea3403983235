#pragma once
// The union-find root of the detector's passes (blobs' runs, segments'
// regions, grouped peaks): path halving, so that repeated finds stay short.

#include <cstddef>
#include <vector>

namespace quadtrack::vision {

template <typename Index>
Index findRoot(std::vector<Index>& parent, Index i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    i = parent[static_cast<std::size_t>(i)] =
        parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
  }
  return i;
}

}  // namespace quadtrack::vision
