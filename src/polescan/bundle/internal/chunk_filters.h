// Internal to the bundle module: HDF5's built-in chunk filters (shuffle,
// deflate, Fletcher32) run outside the library, so that the pixel datasets of
// both bundles are filtered and unfiltered on every core while HDF5 itself,
// which is not thread-safe, only moves stored bytes on one thread. The bytes
// are those H5Dwrite would store; datasets of any other layout are left to
// H5Dread and H5Dwrite (kNotMine, false).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "polescan/bundle/internal/h5.h"

namespace polescan::layout {

// The message for a chunk that cannot be read back.
std::string ChunkReadMessage(const std::string& cause);

// HDF5's own filters on one chunk's bytes, run outside the library so that
// chunks can be filtered on every core (the library runs them on one
// thread and is not thread-safe): what H5Dwrite stores for a chunk of
// `size` bytes through shuffle (of `element_size`-byte elements; none when
// false or 1), deflate at `deflate_level` (0: none; zlib, as HDF5's deflate
// filter calls it) and Fletcher32 (always).
std::vector<std::uint8_t> FilterChunk(const std::uint8_t* data, std::size_t size, std::size_t element_size,
                                      bool shuffle, int deflate_level);

// The filters of a chunked dataset when they are these and in this order
// (each optional): shuffle, deflate, Fletcher32.
struct ChunkFilters {
  bool known = false;  // only those filters, in that order
  bool shuffle = false, deflate = false, fletcher32 = false;
  int deflate_level = 0;
};
ChunkFilters ChunkFiltersOf(hid_t dcpl);

// The reverse of the filters on one chunk's stored bytes, into `out`
// (`size` bytes; `scratch`: room for as many, used to unshuffle). False
// with the reason when the checksum or the deflate stream fails.
bool UnfilterChunk(const std::vector<std::uint8_t>& stored, const ChunkFilters& filters, std::size_t element_size,
                   std::uint8_t* out, std::size_t size, std::vector<std::uint8_t>* scratch, std::string* problem);

// Reads a chunked dataset stored in blocks of whole rows (of its first
// dimension; every other dimension whole), whose file type is
// `memory_type` itself and whose filters are ChunkFilters' known ones:
// HDF5 reads each chunk's stored bytes on this thread (the library is not
// thread-safe) and the filters are undone on every core, as each chunk's
// filter mask says (a skipped deflate or shuffle; a skipped checksum fails).
// kNotMine for any other dataset, and for a chunk never written: read it with
// H5Dread. kFailed names the first chunk that fails (its first row) and why.
enum class RowChunkRead { kDone, kNotMine, kFailed };
RowChunkRead ReadRowChunks(hid_t dataset, hid_t memory_type, void* out, hsize_t* failed_row, std::string* problem);

// ReadRowChunks, and H5Dread of the whole dataset for what it leaves to
// HDF5. False with the reason ("rows from R: ..." for a chunk that fails).
bool ReadWholeDataset(hid_t dataset, hid_t memory_type, void* out, std::string* problem);

// The writer's half: writes all of `data` (of `memory_type`, the file type
// itself) into such a dataset, each chunk filtered on every core by
// FilterChunk and handed to HDF5 as stored bytes in chunk order, the bytes
// H5Dwrite would store. False, writing nothing, for any other dataset
// (those without Fletcher32 too): write it with H5Dwrite.
bool WriteRowChunks(hid_t dataset, hid_t memory_type, const void* data);

}  // namespace polescan::layout
