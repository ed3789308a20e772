#include "polescan/mesh/cell_map.h"

#include <algorithm>
#include <cstdlib>

#include "polescan/util/error.h"

namespace polescan {
namespace {

constexpr int kBits = 21;
constexpr std::int64_t kOffset = std::int64_t(1) << (kBits - 1);
constexpr std::uint64_t kMask = (std::uint64_t(1) << kBits) - 1;
constexpr std::uint64_t kEmpty = ~std::uint64_t(0);

}  // namespace

std::uint64_t PackCell(std::int64_t i, std::int64_t j, std::int64_t k) {
  if (std::abs(i) >= kOffset || std::abs(j) >= kOffset || std::abs(k) >= kOffset) {
    throw InputError("cell lattice: coordinates too large for the cell size");
  }
  return (std::uint64_t(i + kOffset) << (2 * kBits)) | (std::uint64_t(j + kOffset) << kBits) | std::uint64_t(k + kOffset);
}

CellIndex UnpackCell(std::uint64_t key) {
  return {std::int64_t((key >> (2 * kBits)) & kMask) - kOffset, std::int64_t((key >> kBits) & kMask) - kOffset,
          std::int64_t(key & kMask) - kOffset};
}

CellMap::CellMap(std::size_t expected) { Rehash(std::max<std::size_t>(64, 2 * expected)); }

std::size_t CellMap::Slot(std::uint64_t key) const {
  std::uint64_t z = key + 0x9e3779b97f4a7c15ULL;  // SplitMix64 finaliser
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return std::size_t(z ^ (z >> 31)) & mask_;
}

std::pair<std::int32_t, bool> CellMap::Insert(std::uint64_t key, std::int32_t value) {
  if (2 * (size_ + 1) > keys_.size()) Rehash(keys_.size() * 2);
  std::size_t slot = Slot(key);
  while (keys_[slot] != kEmpty) {
    if (keys_[slot] == key) return {values_[slot], false};
    slot = (slot + 1) & mask_;
  }
  keys_[slot] = key;
  values_[slot] = value;
  ++size_;
  return {value, true};
}

std::int32_t CellMap::Find(std::uint64_t key) const {
  std::size_t slot = Slot(key);
  while (keys_[slot] != kEmpty) {
    if (keys_[slot] == key) return values_[slot];
    slot = (slot + 1) & mask_;
  }
  return -1;
}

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
