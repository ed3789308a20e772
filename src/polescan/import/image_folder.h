// A folder of captured images as one pattern stack: which files, in which
// order, and their pixels as grey samples. Images are read through
// OpenImageIO (PNG, TIFF, BMP, JPEG), opened read-only, never modified.
//
//   std::vector<std::string> names = ListImageFiles("capture_0", "graycode_*.png");
//   ImageHeader header = ReadImageHeader("capture_0/graycode_00.png");
//   LoadedImage image = ReadImageFile("capture_0/graycode_00.png", ColorToGrey::kLuma);
//
// Rules (format/import.md): 8- or 16-bit unsigned integer samples; 1 channel
// (grey), 2 (grey + alpha: alpha ignored), 3 (RGB) or 4 (RGBA: alpha ignored).
// Colour becomes grey with the Rec. 601 luma weights
//   grey = round(0.299 R + 0.587 G + 0.114 B)
// (OpenCV's cvtColor weights), computed exactly in integers, or is refused.
// An RGB image whose three channels are equal in every pixel is grey either way.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "polescan/util/image.h"

namespace polescan {

// File names with an image extension, sorted in natural order.
inline const std::vector<std::string>& ImageExtensions() {
  static const std::vector<std::string> extensions = {".png", ".tif", ".tiff", ".bmp", ".jpg", ".jpeg"};
  return extensions;
}

// Natural order: names compare chunk by chunk, runs of digits by their numeric
// value (graycode_2 < graycode_10), everything else byte by byte; names equal
// that way (img_01, img_1) fall back to plain byte order, so the order is total.
bool NaturalLess(const std::string& a, const std::string& b);

// True when `name` matches the shell pattern `pattern` (*, ?, [...]; fnmatch
// without flags). An empty pattern matches everything.
bool MatchesPattern(const std::string& name, const std::string& pattern);

// The names (not paths) of the regular, non-hidden files in `folder` with an
// image extension (any case) matching `pattern`, in natural order. Throws
// InputError naming the folder when it does not exist or is not a folder.
std::vector<std::string> ListImageFiles(const std::string& folder, const std::string& pattern);

enum class ColorToGrey {
  kLuma,    // Rec. 601 luma weights 0.299 R + 0.587 G + 0.114 B, rounded to the nearest integer
  kRefuse,  // an InputError for any image with different R, G, B in some pixel
};
// "luma" or "refuse"; false for anything else.
bool ColorToGreyFromString(const std::string& text, ColorToGrey* mode);
std::string ToString(ColorToGrey mode);

// What a file holds, from its header only.
struct ImageHeader {
  int width = 0;
  int height = 0;
  int channels = 0;      // as stored: 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA
  int sample_bits = 0;   // container: 8 or 16
  int significant_bits = 0;  // from the file's metadata (oiio:BitsPerSample) where it says 9..16, else sample_bits
  std::string format;    // OpenImageIO's format name, "png", "tiff", ...
};

// Throws InputError naming the file when it cannot be opened as an image, is
// not 8- or 16-bit unsigned, has an unsupported channel count, or holds more
// than one subimage (multi-page TIFF).
ImageHeader ReadImageHeader(const std::string& path);

// An image's pixels: `grey` always (1 channel); `rgb` (3 channels) only when
// the file has colour channels and keep_rgb was asked for. Exactly one of the
// 8- and 16-bit members is filled, by the file's sample size.
struct LoadedImage {
  ImageHeader header;
  ImageU8 grey8;
  ImageU16 grey16;
  ImageU8 rgb8;
  ImageU16 rgb16;
};
LoadedImage ReadImageFile(const std::string& path, ColorToGrey mode, bool keep_rgb = false);

}  // namespace polescan
