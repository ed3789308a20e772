// A plain image buffer: rows of pixels, channels interleaved, row-major, no
// padding. pixel(row, column, channel) = data[(row * width + column) * channels + channel].
// Pixel centres lie at integer coordinates (see format/capture-bundle.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace polescan {

template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<T> data;

  Image() = default;
  Image(int width_in, int height_in, int channels_in = 1, T fill = T())
      : width(width_in), height(height_in), channels(channels_in),
        data(std::size_t(width_in) * std::size_t(height_in) * std::size_t(channels_in), fill) {}

  std::size_t num_pixels() const { return std::size_t(width) * std::size_t(height); }
  bool empty() const { return data.empty(); }
  T& at(int row, int column, int channel = 0) {
    return data[(std::size_t(row) * width + column) * channels + channel];
  }
  const T& at(int row, int column, int channel = 0) const {
    return data[(std::size_t(row) * width + column) * channels + channel];
  }
  T* row_ptr(int row) { return data.data() + std::size_t(row) * width * channels; }
  const T* row_ptr(int row) const { return data.data() + std::size_t(row) * width * channels; }
};

using ImageU8 = Image<std::uint8_t>;
using ImageU16 = Image<std::uint16_t>;
using ImageF = Image<float>;

}  // namespace polescan
