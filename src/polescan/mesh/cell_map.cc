#include "polescan/mesh/cell_map.h"

#include <algorithm>
#include <cstdlib>

#include "polescan/util/error.h"

namespace polescan {

void cell_key::ThrowOutOfRange() { throw InputError("cell lattice: coordinates too large for the cell size"); }

CellMap::CellMap(std::size_t expected) { Rehash(std::max<std::size_t>(64, 2 * expected)); }

void CellMap::Rehash(std::size_t capacity) {
  std::size_t n = 1;
  while (n < capacity) n <<= 1;
  std::vector<std::uint64_t> old_keys = std::move(keys_);
  std::vector<std::int32_t> old_values = std::move(values_);
  keys_.assign(n, kEmpty);
  values_.assign(n, -1);
  mask_ = n - 1;
  size_ = 0;
  for (std::size_t s = 0; s < old_keys.size(); ++s) {
    if (old_keys[s] != kEmpty) Insert(old_keys[s], old_values[s]);
  }
}

CellBuckets::CellBuckets(std::vector<std::pair<std::uint64_t, std::int32_t>> keyed) {
  std::sort(keyed.begin(), keyed.end());
  cells_ = CellMap(keyed.size() / 2 + 16);
  entries_.reserve(keyed.size());
  for (std::size_t n = 0; n < keyed.size(); ++n) {
    if (n == 0 || keyed[n].first != keyed[n - 1].first) {
      cells_.Insert(keyed[n].first, std::int32_t(begin_.size()));
      begin_.push_back(std::int32_t(n));
    }
    entries_.push_back(keyed[n].second);
  }
  begin_.push_back(std::int32_t(keyed.size()));
}

}  // namespace polescan
