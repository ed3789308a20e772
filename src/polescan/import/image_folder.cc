#include "polescan/import/image_folder.h"

#include <fnmatch.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

#include <OpenImageIO/imageio.h>

#include "polescan/util/error.h"

namespace polescan {

namespace {

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// Compares the natural chunks of a and b; 0 when equal chunk by chunk.
int NaturalCompare(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (IsDigit(a[i]) && IsDigit(b[j])) {
      std::size_t i_end = i, j_end = j;
      while (i_end < a.size() && IsDigit(a[i_end])) ++i_end;
      while (j_end < b.size() && IsDigit(b[j_end])) ++j_end;
      // The numeric values, compared without overflow: strip leading zeros,
      // then the longer run is larger, else the digits decide.
      std::size_t i_first = i, j_first = j;
      while (i_first + 1 < i_end && a[i_first] == '0') ++i_first;
      while (j_first + 1 < j_end && b[j_first] == '0') ++j_first;
      const std::size_t i_len = i_end - i_first, j_len = j_end - j_first;
      if (i_len != j_len) return i_len < j_len ? -1 : 1;
      const int digits = a.compare(i_first, i_len, b, j_first, j_len);
      if (digits != 0) return digits < 0 ? -1 : 1;
      i = i_end;
      j = j_end;
    } else {
      if (a[i] != b[j]) return (unsigned char)a[i] < (unsigned char)b[j] ? -1 : 1;
      ++i;
      ++j;
    }
  }
  if (i < a.size()) return 1;
  if (j < b.size()) return -1;
  return 0;
}

std::string Lower(std::string text) {
  for (char& c : text) c = char(std::tolower((unsigned char)c));
  return text;
}

bool HasImageExtension(const std::string& name) {
  const std::string ext = Lower(std::filesystem::path(name).extension().string());
  const std::vector<std::string>& known = ImageExtensions();
  return std::find(known.begin(), known.end(), ext) != known.end();
}

// Opens an image read-only without changing its samples: OpenImageIO would
// otherwise premultiply colour by an unassociated alpha channel.
std::unique_ptr<OIIO::ImageInput> OpenImage(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) throw InputError::At(path, "", "image file does not exist");
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto input = OIIO::ImageInput::open(path, &config);
  if (!input) {
    std::string why = OIIO::geterror();
    std::replace(why.begin(), why.end(), '\n', ' ');
    throw InputError::At(path, "", "cannot read the image" + (why.empty() ? std::string() : ": " + why));
  }
  input->threads(1);  // polescan parallelises across files; one thread per file
  return input;
}

ImageHeader HeaderOf(OIIO::ImageInput& input, const std::string& path) {
  const OIIO::ImageSpec& spec = input.spec();
  ImageHeader h;
  h.width = spec.width;
  h.height = spec.height;
  h.channels = spec.nchannels;
  h.format = input.format_name();
  if (spec.format == OIIO::TypeDesc::UINT8) {
    h.sample_bits = 8;
  } else if (spec.format == OIIO::TypeDesc::UINT16) {
    h.sample_bits = 16;
  } else {
    throw InputError::At(path, "", std::string("samples are ") + spec.format.c_str() +
                                       "; polescan imports 8- or 16-bit unsigned integer images");
  }
  h.significant_bits = h.sample_bits;
  if (h.sample_bits == 16) {
    const int bits = spec.get_int_attribute("oiio:BitsPerSample", 16);
    if (bits >= 9 && bits <= 16) h.significant_bits = bits;
  }
  if (spec.depth > 1) throw InputError::At(path, "", "a volume image (depth " + std::to_string(spec.depth) + ")");
  if (h.width <= 0 || h.height <= 0) throw InputError::At(path, "", "the image is empty");
  if (h.channels < 1 || h.channels > 4) {
    throw InputError::At(path, "", std::to_string(h.channels) +
                                       " channels; polescan imports grey, grey + alpha, RGB or RGBA images");
  }
  if (input.seek_subimage(1, 0)) {
    throw InputError::At(path, "", "holds more than one image (multi-page file); give one image per frame");
  }
  input.seek_subimage(0, 0);
  return h;
}

template <typename T>
void Convert(const std::vector<T>& raw, const ImageHeader& h, const std::string& path, ColorToGrey mode, bool keep_rgb,
             Image<T>* grey, Image<T>* rgb) {
  const std::size_t n = std::size_t(h.width) * std::size_t(h.height);
  const int c = h.channels;
  *grey = Image<T>(h.width, h.height, 1);
  if (c <= 2) {
    for (std::size_t i = 0; i < n; ++i) grey->data[i] = raw[i * c];
    return;
  }
  if (mode == ColorToGrey::kRefuse) {
    for (std::size_t i = 0; i < n; ++i) {
      const T* p = &raw[i * c];
      if (p[0] != p[1] || p[1] != p[2]) {
        throw InputError::At(path, "", "a colour image (R, G, B differ at pixel (" + std::to_string(i % h.width) + ", " +
                                           std::to_string(i / h.width) + ")); --color luma converts it to grey");
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const T* p = &raw[i * c];
    // Exact integer Rec. 601 luma, rounded half up; the weights sum to 1, so grey stays grey.
    const std::uint32_t sum = 299u * p[0] + 587u * p[1] + 114u * p[2];
    grey->data[i] = T((sum + 500u) / 1000u);
  }
  if (keep_rgb) {
    *rgb = Image<T>(h.width, h.height, 3);
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) rgb->data[i * 3 + k] = raw[i * c + k];
    }
  }
}

}  // namespace

bool NaturalLess(const std::string& a, const std::string& b) {
  const int natural = NaturalCompare(a, b);
  if (natural != 0) return natural < 0;
  return a < b;
}

bool MatchesPattern(const std::string& name, const std::string& pattern) {
  return pattern.empty() || ::fnmatch(pattern.c_str(), name.c_str(), 0) == 0;
}

std::vector<std::string> ListImageFiles(const std::string& folder, const std::string& pattern) {
  namespace fs = std::filesystem;
  std::error_code error;
  if (!fs::exists(folder, error)) throw InputError::At(folder, "", "image folder does not exist");
  if (!fs::is_directory(folder, error)) throw InputError::At(folder, "", "not a folder");
  std::vector<std::string> names;
  fs::directory_iterator it(folder, error);
  if (error) throw InputError::At(folder, "", "cannot list the folder: " + error.message());
  for (const fs::directory_entry& entry : it) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    if (!entry.is_regular_file(error)) continue;
    if (!HasImageExtension(name) || !MatchesPattern(name, pattern)) continue;
    names.push_back(name);
  }
  std::sort(names.begin(), names.end(), NaturalLess);
  return names;
}

bool ColorToGreyFromString(const std::string& text, ColorToGrey* mode) {
  if (text == "luma") *mode = ColorToGrey::kLuma;
  else if (text == "refuse") *mode = ColorToGrey::kRefuse;
  else return false;
  return true;
}

std::string ToString(ColorToGrey mode) { return mode == ColorToGrey::kLuma ? "luma" : "refuse"; }

ImageHeader ReadImageHeader(const std::string& path) {
  auto input = OpenImage(path);
  return HeaderOf(*input, path);
}

LoadedImage ReadImageFile(const std::string& path, ColorToGrey mode, bool keep_rgb) {
  auto input = OpenImage(path);
  LoadedImage image;
  image.header = HeaderOf(*input, path);
  const ImageHeader& h = image.header;
  const std::size_t count = std::size_t(h.width) * std::size_t(h.height) * std::size_t(h.channels);
  auto read = [&](auto& raw, OIIO::TypeDesc type) {
    raw.resize(count);
    if (!input->read_image(0, 0, 0, h.channels, type, raw.data())) {
      std::string why = input->geterror();
      std::replace(why.begin(), why.end(), '\n', ' ');
      throw InputError::At(path, "", "cannot read the pixels" + (why.empty() ? std::string() : ": " + why));
    }
  };
  if (h.sample_bits == 8) {
    std::vector<std::uint8_t> raw;
    read(raw, OIIO::TypeDesc::UINT8);
    Convert(raw, h, path, mode, keep_rgb, &image.grey8, &image.rgb8);
  } else {
    std::vector<std::uint16_t> raw;
    read(raw, OIIO::TypeDesc::UINT16);
    Convert(raw, h, path, mode, keep_rgb, &image.grey16, &image.rgb16);
  }
  input->close();
  return image;
}

}  // namespace polescan
