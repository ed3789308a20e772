#include "polescan/bundle/internal/chunk_filters.h"

#include <algorithm>
#include <cstring>

#include <tbb/parallel_for.h>
#include <zlib.h>

#include "polescan/util/error.h"

namespace polescan::layout {

std::string ChunkReadMessage(const std::string& cause) {
  return "data cannot be read (" + cause + "): the stored bytes fail their Fletcher32 checksum or are corrupt";
}

namespace {

// HDF5's Fletcher32 (H5_checksum_fletcher32): the bytes taken as big-endian
// 16-bit words (an odd last byte as the high half of one), both sums folded
// to 16 bits every 360 words and at the end.
std::uint32_t Fletcher32(const std::uint8_t* data, std::size_t size) {
  std::uint32_t sum1 = 0, sum2 = 0;
  std::size_t words = size / 2;
  while (words > 0) {
    const std::size_t run = std::min<std::size_t>(words, 360);
    words -= run;
    for (std::size_t k = 0; k < run; ++k, data += 2) {
      sum1 += (std::uint32_t(data[0]) << 8) | std::uint32_t(data[1]);
      sum2 += sum1;
    }
    sum1 = (sum1 & 0xffff) + (sum1 >> 16);
    sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  }
  if (size % 2) {
    sum1 += std::uint32_t(data[0]) << 8;
    sum2 += sum1;
    sum1 = (sum1 & 0xffff) + (sum1 >> 16);
    sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  }
  sum1 = (sum1 & 0xffff) + (sum1 >> 16);
  sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  return (sum2 << 16) | sum1;
}

}  // namespace

std::vector<std::uint8_t> FilterChunk(const std::uint8_t* data, std::size_t size, std::size_t element_size,
                                      bool shuffle, int deflate_level) {
  std::vector<std::uint8_t> shuffled;
  if (shuffle && element_size > 1) {
    // Each element's k-th byte into plane k (trailing bytes of a partial
    // element stay where they are, as in HDF5's shuffle).
    shuffled.resize(size);
    const std::size_t elements = size / element_size;
    for (std::size_t k = 0; k < element_size; ++k) {
      for (std::size_t e = 0; e < elements; ++e) shuffled[k * elements + e] = data[e * element_size + k];
    }
    std::memcpy(shuffled.data() + elements * element_size, data + elements * element_size, size - elements * element_size);
    data = shuffled.data();
  }
  std::vector<std::uint8_t> stored;
  if (deflate_level > 0) {
    // HDF5's deflate filter: compress2 into a buffer of 1.001 x the input + 12 bytes.
    uLongf length = uLongf(double(size) * 1.001) + 12;
    stored.resize(std::size_t(length) + 4);
    if (compress2(stored.data(), &length, data, uLong(size), deflate_level) != Z_OK) {
      throw InternalError("deflate of a chunk failed");
    }
    stored.resize(std::size_t(length) + 4);
  } else {
    stored.resize(size + 4);
    std::memcpy(stored.data(), data, size);
  }
  const std::size_t payload = stored.size() - 4;
  const std::uint32_t sum = Fletcher32(stored.data(), payload);
  for (int b = 0; b < 4; ++b) stored[payload + std::size_t(b)] = std::uint8_t(sum >> (8 * b));  // little-endian
  return stored;
}

ChunkFilters ChunkFiltersOf(hid_t dcpl) {
  ChunkFilters f;
  int stage = 0;  // the next filter allowed: 0 shuffle, 1 deflate, 2 Fletcher32
  const int count = H5Pget_nfilters(dcpl);
  if (count < 0) return f;
  for (int i = 0; i < count; ++i) {
    unsigned flags = 0, config = 0;
    unsigned level = 0;
    std::size_t values = 1;  // (in: room for one value, the deflate level; out: how many there are)
    const H5Z_filter_t id = H5Pget_filter2(dcpl, unsigned(i), &flags, &values, &level, 0, nullptr, &config);
    if (id == H5Z_FILTER_SHUFFLE && stage <= 0) {
      f.shuffle = true;
      stage = 1;
    } else if (id == H5Z_FILTER_DEFLATE && stage <= 1) {
      f.deflate = true;
      f.deflate_level = int(level);
      stage = 2;
    } else if (id == H5Z_FILTER_FLETCHER32 && stage <= 2) {
      f.fletcher32 = true;
      stage = 3;
    } else {
      return ChunkFilters{};
    }
  }
  f.known = true;
  return f;
}

bool UnfilterChunk(const std::vector<std::uint8_t>& stored, const ChunkFilters& filters, std::size_t element_size,
                   std::uint8_t* out, std::size_t size, std::vector<std::uint8_t>* scratch, std::string* problem) {
  std::size_t length = stored.size();
  const std::uint8_t* bytes = stored.data();
  if (filters.fletcher32) {
    if (length < 4) {
      *problem = "a chunk shorter than its Fletcher32 checksum";
      return false;
    }
    length -= 4;
    std::uint32_t kept = 0;
    for (int b = 0; b < 4; ++b) kept |= std::uint32_t(bytes[length + std::size_t(b)]) << (8 * b);
    const std::uint32_t sum = Fletcher32(bytes, length);
    // (HDF5 also takes the sum with the bytes of each 16-bit half swapped:
    // what its releases up to 1.6.2 computed on little-endian machines.)
    const std::uint32_t legacy = ((sum & 0x00ff00ffu) << 8) | ((sum >> 8) & 0x00ff00ffu);
    if (kept != sum && kept != legacy) {
      *problem = "Fletcher32 checksum mismatch";
      return false;
    }
  }
  const bool unshuffle = filters.shuffle && element_size > 1;
  if (unshuffle) scratch->resize(size);
  std::uint8_t* target = unshuffle ? scratch->data() : out;
  if (filters.deflate) {
    uLongf inflated = uLongf(size);
    if (uncompress(target, &inflated, bytes, uLong(length)) != Z_OK || inflated != size) {
      *problem = "the deflate stream is corrupt or of the wrong length";
      return false;
    }
  } else {
    if (length != size) {
      *problem = "a chunk of the wrong size";
      return false;
    }
    std::memcpy(target, bytes, size);
  }
  if (unshuffle) {
    const std::size_t elements = size / element_size;
    for (std::size_t e = 0; e < elements; ++e) {
      for (std::size_t k = 0; k < element_size; ++k) out[e * element_size + k] = target[k * elements + e];
    }
    std::memcpy(out + elements * element_size, target + elements * element_size, size - elements * element_size);
  }
  return true;
}

namespace {

// A dataset stored in blocks of whole rows (ReadRowChunks), as its chunks
// lie: `known` false for any other.
struct RowChunks {
  bool known = false;
  ChunkFilters filters;
  int rank = 0;
  std::size_t element = 0, row_bytes = 0, rows = 0, rows_per_chunk = 0, chunks = 0;
  std::size_t chunk_bytes() const { return rows_per_chunk * row_bytes; }
  // Rows of chunk c within the dataset (the last chunk may hold fewer).
  std::size_t rows_in(std::size_t c) const { return std::min(rows_per_chunk, rows - c * rows_per_chunk); }
};

RowChunks RowChunksOf(hid_t dataset, hid_t memory_type) {
  RowChunks r;
  h5::Id type(H5Dget_type(dataset));
  if (!type.valid() || H5Tequal(type.get(), memory_type) <= 0) return r;
  h5::Id dcpl(H5Dget_create_plist(dataset));
  if (!dcpl.valid() || H5Pget_layout(dcpl.get()) != H5D_CHUNKED) return r;
  h5::Id space(H5Dget_space(dataset));
  const int rank = space.valid() ? H5Sget_simple_extent_ndims(space.get()) : -1;
  if (rank < 1 || rank > 8) return r;
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank)), chunk(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  if (H5Pget_chunk(dcpl.get(), rank, chunk.data()) != rank || chunk[0] < 1) return r;
  for (int d = 1; d < rank; ++d) {
    if (chunk[std::size_t(d)] != dims[std::size_t(d)]) return r;
  }
  r.filters = ChunkFiltersOf(dcpl.get());
  if (!r.filters.known) return r;
  r.rank = rank;
  r.element = H5Tget_size(type.get());
  r.row_bytes = r.element;
  for (int d = 1; d < rank; ++d) r.row_bytes *= std::size_t(dims[std::size_t(d)]);
  r.rows = std::size_t(dims[0]);
  r.rows_per_chunk = std::size_t(chunk[0]);
  r.chunks = (r.rows + r.rows_per_chunk - 1) / r.rows_per_chunk;
  r.known = true;
  return r;
}

}  // namespace

RowChunkRead ReadRowChunks(hid_t dataset, hid_t memory_type, void* out, hsize_t* failed_row, std::string* problem) {
  const RowChunks layout = RowChunksOf(dataset, memory_type);
  if (!layout.known) return RowChunkRead::kNotMine;
  std::vector<std::vector<std::uint8_t>> stored(layout.chunks);
  std::vector<ChunkFilters> applied(layout.chunks, layout.filters);
  std::vector<hsize_t> offset(static_cast<std::size_t>(layout.rank), 0);
  // The most any of the filters can store for a chunk: deflate's worst case
  // (zlib's compressBound) and the checksum. The stored size and the filter
  // mask come from the chunk index, which HDF5 does not checksum.
  const std::size_t most = layout.chunk_bytes() + layout.chunk_bytes() / 1000 + 64;
  for (std::size_t c = 0; c < layout.chunks; ++c) {
    offset[0] = hsize_t(c * layout.rows_per_chunk);
    hsize_t bytes = 0;
    std::uint32_t skipped = 0;
    if (H5Dget_chunk_storage_size(dataset, offset.data(), &bytes) < 0 || bytes == 0) return RowChunkRead::kNotMine;
    *failed_row = offset[0];
    if (bytes > most) {
      *problem = "the chunk index gives a stored size of " + std::to_string(bytes) + " bytes, more than the filters can make of " +
                 std::to_string(layout.chunk_bytes());
      return RowChunkRead::kFailed;
    }
    stored[c].resize(std::size_t(bytes));
    if (H5Dread_chunk(dataset, H5P_DEFAULT, offset.data(), &skipped, stored[c].data()) < 0) {
      *problem = h5::ErrorStackText();
      return RowChunkRead::kFailed;
    }
    // A filter HDF5 skipped for this chunk (bit i: the pipeline's i-th): an
    // optional one (deflate, shuffle) when it did not help; never the checksum.
    // Undone here as HDF5 would, with the sizes checked (HDF5 itself copies
    // past its buffer when the mask disagrees with the bytes).
    if (skipped != 0) {
      ChunkFilters& f = applied[c];
      int bit = 0;
      for (bool* on : {&f.shuffle, &f.deflate}) {
        if (!*on) continue;
        if (skipped & (1u << bit)) *on = false;
        ++bit;
      }
      if (f.fletcher32 && (skipped & (1u << bit))) {
        *problem = "the chunk was stored without its Fletcher32 checksum (filter mask " + std::to_string(skipped) + ")";
        return RowChunkRead::kFailed;
      }
      if (skipped >> (bit + (f.fletcher32 ? 1 : 0))) {
        *problem = "the chunk's filter mask " + std::to_string(skipped) + " names filters the dataset does not have";
        return RowChunkRead::kFailed;
      }
    }
  }
  std::vector<std::string> problems(layout.chunks);
  auto* bytes = static_cast<std::uint8_t*>(out);
  tbb::parallel_for(std::size_t(0), layout.chunks, [&](std::size_t c) {
    const std::size_t count = layout.rows_in(c);
    std::uint8_t* rows = bytes + c * layout.rows_per_chunk * layout.row_bytes;
    std::vector<std::uint8_t> scratch, partial;
    // A partial last chunk is stored whole: undone into a chunk of its own.
    if (count < layout.rows_per_chunk) partial.resize(layout.chunk_bytes());
    std::uint8_t* target = partial.empty() ? rows : partial.data();
    if (UnfilterChunk(stored[c], applied[c], layout.element, target, layout.chunk_bytes(), &scratch, &problems[c]) &&
        !partial.empty()) {
      std::memcpy(rows, partial.data(), count * layout.row_bytes);
    }
    std::vector<std::uint8_t>().swap(stored[c]);
  });
  for (std::size_t c = 0; c < layout.chunks; ++c) {
    if (!problems[c].empty()) {
      *failed_row = hsize_t(c * layout.rows_per_chunk);
      *problem = problems[c];
      return RowChunkRead::kFailed;
    }
  }
  return RowChunkRead::kDone;
}

bool ReadWholeDataset(hid_t dataset, hid_t memory_type, void* out, std::string* problem) {
  hsize_t failed_row = 0;
  std::string why;
  switch (ReadRowChunks(dataset, memory_type, out, &failed_row, &why)) {
    case RowChunkRead::kDone:
      return true;
    case RowChunkRead::kFailed:
      *problem = "rows from " + std::to_string(failed_row) + ": " + ChunkReadMessage(why);
      return false;
    case RowChunkRead::kNotMine:
      break;
  }
  if (H5Dread(dataset, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) {
    *problem = ChunkReadMessage(h5::ErrorStackText());
    return false;
  }
  return true;
}

bool WriteRowChunks(hid_t dataset, hid_t memory_type, const void* data) {
  const RowChunks layout = RowChunksOf(dataset, memory_type);
  if (!layout.known || !layout.filters.fletcher32) return false;
  const int level = layout.filters.deflate ? layout.filters.deflate_level : 0;
  std::vector<std::vector<std::uint8_t>> stored(layout.chunks);
  const auto* bytes = static_cast<const std::uint8_t*>(data);
  tbb::parallel_for(std::size_t(0), layout.chunks, [&](std::size_t c) {
    const std::uint8_t* rows = bytes + c * layout.rows_per_chunk * layout.row_bytes;
    const std::size_t count = layout.rows_in(c);
    if (count == layout.rows_per_chunk) {
      stored[c] = FilterChunk(rows, layout.chunk_bytes(), layout.element, layout.filters.shuffle, level);
    } else {
      // A partial last chunk is padded with zeros, HDF5's fill.
      std::vector<std::uint8_t> padded(layout.chunk_bytes(), 0);
      std::memcpy(padded.data(), rows, count * layout.row_bytes);
      stored[c] = FilterChunk(padded.data(), padded.size(), layout.element, layout.filters.shuffle, level);
    }
  });
  std::vector<hsize_t> offset(static_cast<std::size_t>(layout.rank), 0);
  for (std::size_t c = 0; c < layout.chunks; ++c) {
    offset[0] = hsize_t(c * layout.rows_per_chunk);
    h5::Check(H5Dwrite_chunk(dataset, H5P_DEFAULT, 0, offset.data(), stored[c].size(), stored[c].data()),
              "write chunk");
  }
  return true;
}

}  // namespace polescan::layout
