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
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace polescan {

// 21 bits per axis, offset so that negative cells work (|index| < 2^20, about
// +-10^6 cells). InputError beyond that range.
std::uint64_t PackCell(std::int64_t i, std::int64_t j, std::int64_t k);
inline std::uint64_t PackCell(const Eigen::Vector3i& cell) { return PackCell(cell.x(), cell.y(), cell.z()); }

struct CellIndex {
  std::int64_t i, j, k;
};
// The inverse of PackCell.
CellIndex UnpackCell(std::uint64_t key);

// uint64 cell key -> int32, linear probing. Where a key sits depends on the
// order of insertion, what Find returns does not, so everything built on it is
// deterministic.
class CellMap {
 public:
  explicit CellMap(std::size_t expected = 1024);
  // The value stored for key, inserting `value` when absent; second = inserted.
  std::pair<std::int32_t, bool> Insert(std::uint64_t key, std::int32_t value);
  std::int32_t Find(std::uint64_t key) const;  // -1 when absent
  std::size_t size() const { return size_; }

 private:
  std::size_t Slot(std::uint64_t key) const;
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
