#include "polescan/range/range_fragments.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace polescan {

std::vector<int> LabelDepthFragments(const RangeImage& image, float min_step_mm, float step_fraction,
                                     std::vector<int>* sizes) {
  const int w = image.width, h = image.height;
  std::vector<int> label(image.num_pixels(), -1);
  std::vector<std::size_t> stack;
  sizes->clear();
  for (std::size_t start = 0; start < image.num_pixels(); ++start) {
    if (image.mask[start] != kRangeValid || label[start] >= 0) continue;
    const int id = int(sizes->size());
    int count = 0;
    label[start] = id;
    stack.push_back(start);
    while (!stack.empty()) {
      const std::size_t i = stack.back();
      stack.pop_back();
      ++count;
      const int x = int(i % std::size_t(w)), y = int(i / std::size_t(w));
      const float z = image.xyz_mm[3 * i + 2];
      const float step = std::max(min_step_mm, step_fraction * z);
      const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
      for (int k = 0; k < 4; ++k) {
        if (nx[k] < 0 || ny[k] < 0 || nx[k] >= w || ny[k] >= h) continue;
        const std::size_t j = std::size_t(ny[k]) * std::size_t(w) + std::size_t(nx[k]);
        if (label[j] >= 0 || image.mask[j] != kRangeValid || std::abs(image.xyz_mm[3 * j + 2] - z) > step) continue;
        label[j] = id;
        stack.push_back(j);
      }
    }
    sizes->push_back(count);
  }
  return label;
}

}  // namespace polescan
