#include "polescan/calib/texture_grey.h"

#include <cstdint>

namespace polescan {

cv::Mat GreyTexture(const RangeImage& image) {
  cv::Mat grey(image.height, image.width, CV_8UC1);
  const std::size_t channels = std::size_t(image.texture_channels);
  const double scale = 255.0 / image.full_scale() / double(channels);
  for (int y = 0; y < image.height; ++y) {
    const std::uint16_t* row = image.texture.data.data() + std::size_t(y) * std::size_t(image.width) * channels;
    std::uint8_t* out = grey.ptr<std::uint8_t>(y);
    for (int x = 0; x < image.width; ++x) {
      double sum = 0;
      for (std::size_t c = 0; c < channels; ++c) sum += row[std::size_t(x) * channels + c];
      out[x] = cv::saturate_cast<std::uint8_t>(sum * scale);
    }
  }
  return grey;
}

}  // namespace polescan
