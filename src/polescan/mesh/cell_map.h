// Integer lattice cells as 64-bit keys, and an open-addressing map from those
// keys to int32 values: the one cell hash that the point grid, the
// closest-point grid, marching tetrahedra and the Poisson lattice share.
//
//   CellMap map;
//   const auto [value, inserted] = map.Insert(PackCell(i, j, k), next_id);
//   const std::int32_t found = map.Find(PackCell(i, j, k));   // -1 when absent
//
// Packing is monotone in (i, j, k) lexicographic order, so sorting keys sorts
// cells in lattice order (k fastest).
#pragma once

#include <cstdint>
#include <cstdlib>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace polescan {

namespace cell_key {
constexpr int kBits = 21;
constexpr std::int64_t kOffset = std::int64_t(1) << (kBits - 1);
constexpr std::uint64_t kMask = (std::uint64_t(1) << kBits) - 1;
[[noreturn]] void ThrowOutOfRange();
}  // namespace cell_key

// 21 bits per axis, offset so that negative cells work (|index| < 2^20, about
// +-10^6 cells). InputError beyond that range. Inline, with the map's probes:
// marching tetrahedra and the grids call them for every cell they touch.
inline std::uint64_t PackCell(std::int64_t i, std::int64_t j, std::int64_t k) {
  using namespace cell_key;
  if (std::abs(i) >= kOffset || std::abs(j) >= kOffset || std::abs(k) >= kOffset) ThrowOutOfRange();
  return (std::uint64_t(i + kOffset) << (2 * kBits)) | (std::uint64_t(j + kOffset) << kBits) | std::uint64_t(k + kOffset);
}
inline std::uint64_t PackCell(const Eigen::Vector3i& cell) { return PackCell(cell.x(), cell.y(), cell.z()); }

struct CellIndex {
  std::int64_t i, j, k;
};
// The inverse of PackCell.
inline CellIndex UnpackCell(std::uint64_t key) {
  using namespace cell_key;
  return {std::int64_t((key >> (2 * kBits)) & kMask) - kOffset, std::int64_t((key >> kBits) & kMask) - kOffset,
          std::int64_t(key & kMask) - kOffset};
}

// uint64 cell key -> int32, linear probing. Where a key sits depends on the
// order of insertion, what Find returns does not, so everything built on it is
// deterministic.
class CellMap {
 public:
  explicit CellMap(std::size_t expected = 1024);
  // The value stored for key, inserting `value` when absent; second = inserted.
  std::pair<std::int32_t, bool> Insert(std::uint64_t key, std::int32_t value) {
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
  // -1 when absent.
  std::int32_t Find(std::uint64_t key) const {
    std::size_t slot = Slot(key);
    while (keys_[slot] != kEmpty) {
      if (keys_[slot] == key) return values_[slot];
      slot = (slot + 1) & mask_;
    }
    return -1;
  }
  std::size_t size() const { return size_; }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
  std::size_t Slot(std::uint64_t key) const {
    std::uint64_t z = key + 0x9e3779b97f4a7c15ULL;  // SplitMix64 finaliser
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return std::size_t(z ^ (z >> 31)) & mask_;
  }
  void Rehash(std::size_t capacity);
  std::vector<std::uint64_t> keys_;
  std::vector<std::int32_t> values_;
  std::size_t mask_ = 0, size_ = 0;
};

// Int32 entries (point or face indices) bucketed by cell, in one array:
// built from (cell key, entry) pairs, sorted, so the entries of a cell sit
// together in ascending order whatever order the pairs came in.
class CellBuckets {
 public:
  CellBuckets() = default;
  explicit CellBuckets(std::vector<std::pair<std::uint64_t, std::int32_t>> keyed);
  // Slots [first, second) hold the entries of cell `key` (empty when absent).
  std::pair<std::int32_t, std::int32_t> Slots(std::uint64_t key) const {
    const std::int32_t cell = cells_.Find(key);
    if (cell < 0) return {0, 0};
    return {begin_[std::size_t(cell)], begin_[std::size_t(cell) + 1]};
  }
  std::int32_t entry(std::int32_t slot) const { return entries_[std::size_t(slot)]; }
  std::size_t size() const { return entries_.size(); }

 private:
  CellMap cells_;                      // cell key -> occupied cell number
  std::vector<std::int32_t> begin_;    // per occupied cell: its first slot (and a final end)
  std::vector<std::int32_t> entries_;  // grouped by cell
};

}  // namespace polescan
