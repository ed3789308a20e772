// Test helpers: small synthetic captures written as image files with
// OpenImageIO, and OpenCV FileStorage calibration text.
#pragma once

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "polescan/rig/sequence.h"
#include "polescan/util/image.h"
#include "tests/support/testing.h"

namespace polescan::import_testing {

namespace fs = std::filesystem;

inline fs::path FreshDir(const std::string& name) { return polescan::testing::FreshDir("import", name); }

// Writes samples (8- or 16-bit, `channels` interleaved) in the format its extension names.
template <typename T>
void WriteImage(const fs::path& path, int width, int height, int channels, const std::vector<T>& data) {
  const OIIO::TypeDesc type = sizeof(T) == 1 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16;
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) throw std::runtime_error("no writer for " + path.string());
  OIIO::ImageSpec spec(width, height, channels, type);
  if (path.extension() == ".jpg") spec.attribute("Compression", "jpeg:100");
  spec.attribute("oiio:UnassociatedAlpha", 1);  // store the samples as given (no un-premultiplying)
  if (!out->open(path.string(), spec) || !out->write_image(type, data.data()) || !out->close()) {
    throw std::runtime_error("cannot write " + path.string() + ": " + out->geterror());
  }
}

template <typename T>
void WriteImage(const fs::path& path, const Image<T>& image) {
  WriteImage(path, image.width, image.height, image.channels, image.data);
}

// What a camera of width x height looking straight at the projector sees in
// frame f: camera pixel (x, y) shows projector pixel (x * pw / width, y * ph / height).
inline ImageU16 RenderFrame(const PatternSequence& s, int f, int width, int height, int pw, int ph, int lit = 200,
                            int dark = 30) {
  ImageU16 image(width, height, 1);
  const FrameSpec& spec = s.frames[std::size_t(f)];
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      bool on = false;
      if (spec.role == FrameRole::kWhite) {
        on = true;
      } else if (spec.role == FrameRole::kGrayCode || spec.role == FrameRole::kBinaryCode) {
        const AxisCoding& axis = *s.Axis(spec.axis);
        const double c = spec.axis == PatternAxis::kU ? double(x) * pw / width : double(y) * ph / height;
        const long stripe = long((c + 0.5 - axis.offset_px) / axis.stripe_width_px);
        const long code = spec.role == FrameRole::kGrayCode ? stripe ^ (stripe >> 1) : stripe;
        on = ((code >> spec.bit) & 1) != (spec.inverse ? 1 : 0);
      }
      // A little texture so that frames differ beyond their stripes.
      image.at(y, x) = std::uint16_t((on ? lit : dark) + (x + 3 * y) % 7);
    }
  }
  return image;
}

inline ImageU8 ToU8(const ImageU16& image) {
  ImageU8 out(image.width, image.height, image.channels);
  for (std::size_t i = 0; i < image.data.size(); ++i) out.data[i] = std::uint8_t(std::min<int>(image.data[i], 255));
  return out;
}

// Writes every frame of `s` as `<dir>/<prefix><f><ext>` (8-bit grey); returns the frames.
inline std::vector<ImageU8> WriteCapture(const fs::path& dir, const PatternSequence& s, int width, int height, int pw,
                                         int ph, const std::string& prefix = "graycode_",
                                         const std::string& ext = ".png") {
  std::vector<ImageU8> frames;
  for (int f = 0; f < s.num_frames(); ++f) {
    frames.push_back(ToU8(RenderFrame(s, f, width, height, pw, ph)));
    WriteImage(dir / (prefix + std::to_string(f) + ext), frames.back());
  }
  return frames;
}

inline std::string OpenCvMatrix(const std::string& name, int rows, int cols, const std::vector<double>& values) {
  std::string text = fmt::format("<{} type_id=\"opencv-matrix\">\n  <rows>{}</rows>\n  <cols>{}</cols>\n  <dt>d</dt>\n  <data>\n   ",
                                 name, rows, cols);
  for (double v : values) text += fmt::format(" {:.17g}", v);
  return text + "</data></" + name + ">\n";
}

struct CalibrationText {
  std::vector<double> cam_int = {80, 0, 31.5, 0, 80, 23.5, 0, 0, 1};
  std::vector<double> cam_dist = {0.01, -0.02, 0.001, 0.002, 0.003};
  std::vector<double> proj_int = {1200, 0, 511.5, 0, 1200, 383.5, 0, 0, 1};
  std::vector<double> proj_dist = {-0.01, 0.02, 0, 0, 0};
  // A small rotation about x (0.1 rad) and a 100 mm baseline along -y.
  std::vector<double> rotation = {1, 0, 0, 0, 0.99500416527802582, -0.099833416646828155, 0, 0.099833416646828155,
                                  0.99500416527802582};
  std::vector<double> translation = {5, -100, 10};
  std::string rotation_key = "roration";
  std::vector<std::string> leave_out;

  std::string Xml() const {
    auto has = [&](const std::string& k) { return std::find(leave_out.begin(), leave_out.end(), k) == leave_out.end(); };
    std::string text = "<?xml version=\"1.0\"?>\n<opencv_storage>\n";
    if (has("cam_int")) text += OpenCvMatrix("cam_int", 3, 3, cam_int);
    if (has("cam_dist")) text += OpenCvMatrix("cam_dist", 1, int(cam_dist.size()), cam_dist);
    if (has("proj_int")) text += OpenCvMatrix("proj_int", 3, 3, proj_int);
    if (has("proj_dist")) text += OpenCvMatrix("proj_dist", 1, int(proj_dist.size()), proj_dist);
    if (has(rotation_key)) {
      text += OpenCvMatrix(rotation_key, rotation.size() == 9 ? 3 : int(rotation.size()), rotation.size() == 9 ? 3 : 1,
                           rotation);
    }
    if (has("translation")) text += OpenCvMatrix("translation", 3, 1, translation);
    return text + "</opencv_storage>\n";
  }
  void Write(const fs::path& path) const { std::ofstream(path) << Xml(); }
};

inline void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

}  // namespace polescan::import_testing
