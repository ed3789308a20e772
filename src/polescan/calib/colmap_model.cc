#include "polescan/calib/colmap_model.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <system_error>
#include <unordered_map>
#include <utility>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

constexpr const char* kCamerasFile = "cameras.txt";
constexpr const char* kImagesFile = "images.txt";
constexpr const char* kPointsFile = "points3D.txt";

// COLMAP puts the centre of the top-left pixel at (0.5, 0.5), polescan at (0, 0).
constexpr double kColmapPixelShift = 0.5;

// 17 significant digits: every double round-trips, also through COLMAP's
// parser, which reads into a long double first (a shortest representation can
// lie so close to a rounding boundary that the second rounding goes wrong).
std::string FormatNumber(double value) { return fmt::format("{:.17g}", value); }

// (IMAGE_ID, POINT2D_IDX) of every observation of a point.
using Track = std::vector<std::pair<std::int64_t, std::size_t>>;

bool HasWhitespace(const std::string& text) {
  return std::any_of(text.begin(), text.end(), [](unsigned char c) { return std::isspace(c) != 0; });
}

// Every reason the model cannot be written, checked before anything is written.
void CheckWritable(const std::string& folder, const ColmapModel& model) {
  std::unordered_map<std::int64_t, std::size_t> point_index;
  for (const ColmapPoint& point : model.points) {
    const std::string where = "point " + std::to_string(point.id);
    if (point.id < 0) throw InputError::At(folder, where, "ids must not be negative");
    if (!point_index.emplace(point.id, 0).second) throw InputError::At(folder, where, "the id is used twice");
    if (!point.world.allFinite()) throw InputError::At(folder, where, "non-finite position");
    if (!std::isfinite(point.error)) throw InputError::At(folder, where, "non-finite error");
  }
  std::unordered_map<std::string, std::size_t> image_of_name;
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    const ColmapImage& image = model.images[i];
    if (image.name.empty()) throw InputError::At(folder, "image " + std::to_string(i), "the name is empty");
    const std::string where = "image " + image.name;
    if (HasWhitespace(image.name)) {
      throw InputError::At(folder, where, "the name contains whitespace, which COLMAP's text format cannot hold");
    }
    if (const auto [it, inserted] = image_of_name.emplace(image.name, i); !inserted) {
      throw InputError::At(folder, where, "the name is also that of image " + std::to_string(it->second));
    }
    if (image.camera.skew != 0) {
      throw InputError::At(folder, where, "camera skew " + FormatNumber(image.camera.skew) +
                                              " px: COLMAP's camera models have no skew");
    }
    if (const std::string why = image.camera.Validate(); !why.empty()) {
      throw InputError::At(folder, where, "camera: " + why);
    }
    Rigid3d checked;
    std::string why;
    if (!Rigid3d::FromMatrix(image.world_from_camera.ToMatrix(), &checked, &why)) {
      throw InputError::At(folder, where, "world_from_camera: " + why);
    }
    for (std::size_t k = 0; k < image.observations.size(); ++k) {
      const ColmapObservation& observation = image.observations[k];
      if (!observation.pixel.allFinite()) {
        throw InputError::At(folder, where, "observation " + std::to_string(k) + ": non-finite pixel");
      }
      if (observation.point_id != kNoColmapPoint && point_index.count(observation.point_id) == 0) {
        throw InputError::At(folder, where,
                             "observation " + std::to_string(k) + ": point_id " +
                                 std::to_string(observation.point_id) + " is not a point of the model");
      }
    }
  }
}

std::string CamerasText(const ColmapModel& model) {
  std::string text =
      "# Camera list with one line of data per camera:\n"
      "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  text += fmt::format("# Number of cameras: {}\n", model.images.size());
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    const CameraModel& c = model.images[i].camera;
    const auto& [k1, k2, p1, p2, k3] = c.distortion;
    const bool full = k3 != 0;
    text += fmt::format("{} {} {} {}", i + 1, full ? "FULL_OPENCV" : "OPENCV", c.width, c.height);
    std::vector<double> params = {c.fx, c.fy, c.cx + kColmapPixelShift, c.cy + kColmapPixelShift, k1, k2, p1, p2};
    if (full) params.insert(params.end(), {k3, 0.0, 0.0, 0.0});
    for (const double p : params) text += " " + FormatNumber(p);
    text += "\n";
  }
  return text;
}

std::string ImagesText(const ColmapModel& model) {
  std::size_t observations_with_point = 0;
  for (const ColmapImage& image : model.images) {
    for (const ColmapObservation& observation : image.observations) {
      if (observation.point_id != kNoColmapPoint) ++observations_with_point;
    }
  }
  const double mean_observations =
      model.images.empty() ? 0.0 : double(observations_with_point) / double(model.images.size());
  std::string text =
      "# Image list with two lines of data per image:\n"
      "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      "#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  text += fmt::format("# Number of images: {}, mean observations per image: {}\n", model.images.size(),
                      FormatNumber(mean_observations));
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    const ColmapImage& image = model.images[i];
    const Rigid3d camera_from_world = image.world_from_camera.Inverse();
    Eigen::Quaterniond q(camera_from_world.rotation);
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();  // one of the two signs, for the same bytes every time
    const Eigen::Vector3d& t = camera_from_world.translation;
    text += fmt::format("{} {} {} {} {} {} {} {} {} {}\n", i + 1, FormatNumber(q.w()), FormatNumber(q.x()),
                        FormatNumber(q.y()), FormatNumber(q.z()), FormatNumber(t.x()), FormatNumber(t.y()),
                        FormatNumber(t.z()), i + 1, image.name);
    std::string points;
    for (const ColmapObservation& observation : image.observations) {
      if (!points.empty()) points += ' ';
      points += FormatNumber(observation.pixel.x() + kColmapPixelShift) + " " +
                FormatNumber(observation.pixel.y() + kColmapPixelShift) + " " + std::to_string(observation.point_id);
    }
    text += points + "\n";  // an empty line when the image has no observations, as COLMAP writes it
  }
  return text;
}

std::string PointsText(const ColmapModel& model) {
  std::unordered_map<std::int64_t, std::size_t> point_index;
  for (std::size_t p = 0; p < model.points.size(); ++p) point_index[model.points[p].id] = p;
  std::vector<Track> tracks(model.points.size());
  std::size_t track_elements = 0;
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    const std::vector<ColmapObservation>& observations = model.images[i].observations;
    for (std::size_t k = 0; k < observations.size(); ++k) {
      if (observations[k].point_id == kNoColmapPoint) continue;
      tracks[point_index.at(observations[k].point_id)].emplace_back(std::int64_t(i + 1), k);
      ++track_elements;
    }
  }
  const double mean_track_length =
      model.points.empty() ? 0.0 : double(track_elements) / double(model.points.size());
  std::string text =
      "# 3D point list with one line of data per point:\n"
      "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
  text += fmt::format("# Number of points: {}, mean track length: {}\n", model.points.size(),
                      FormatNumber(mean_track_length));
  for (std::size_t p = 0; p < model.points.size(); ++p) {
    const ColmapPoint& point = model.points[p];
    text += fmt::format("{} {} {} {} {} {} {} {}", point.id, FormatNumber(point.world.x()),
                        FormatNumber(point.world.y()), FormatNumber(point.world.z()), point.rgb[0], point.rgb[1],
                        point.rgb[2], FormatNumber(point.error));
    for (const auto& [image_id, point2d_index] : tracks[p]) text += fmt::format(" {} {}", image_id, point2d_index);
    text += "\n";
  }
  return text;
}

void WriteTemporary(const AtomicOutput& output, const std::string& contents) {
  std::ofstream file(output.temp_path(), std::ios::binary | std::ios::trunc);
  if (!file) throw InternalError(output.final_path() + ": cannot create " + output.temp_path());
  file.write(contents.data(), std::streamsize(contents.size()));
  file.flush();
  if (!file) throw InternalError(output.final_path() + ": write failed");
}

// ---- reading ----

// The lines of a file, each without its line break and surrounding blanks.
std::vector<std::string> Lines(const std::string& path) {
  const std::string contents = ReadFileToString(path);
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < contents.size()) {
    std::size_t end = contents.find('\n', start);
    if (end == std::string::npos) end = contents.size();
    std::size_t first = start, last = end;
    while (first < last && std::isspace(static_cast<unsigned char>(contents[first]))) ++first;
    while (last > first && std::isspace(static_cast<unsigned char>(contents[last - 1]))) --last;
    lines.push_back(contents.substr(first, last - first));
    start = end + 1;
  }
  return lines;
}

bool IsSkipped(const std::string& line) { return line.empty() || line[0] == '#'; }

std::vector<std::string> Tokens(const std::string& line) {
  std::vector<std::string> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    const std::size_t start = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
  return tokens;
}

// Errors of one line of one file: "<file>: line N: <problem>".
class LineContext {
 public:
  LineContext(const std::string& path, std::size_t line_index) : path_(path), line_number_(line_index + 1) {}

  [[noreturn]] void Fail(const std::string& problem) const {
    throw InputError::At(path_, "line " + std::to_string(line_number_), problem);
  }

  double Double(const std::string& token, const char* field) const {
    double value = 0;
    const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (error != std::errc() || end != token.data() + token.size() || !std::isfinite(value)) {
      Fail(std::string(field) + " \"" + token + "\" is not a finite number");
    }
    return value;
  }

  std::int64_t Integer(const std::string& token, const char* field, std::int64_t min, std::int64_t max) const {
    std::int64_t value = 0;
    const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (error != std::errc() || end != token.data() + token.size()) {
      Fail(std::string(field) + " \"" + token + "\" is not an integer");
    }
    if (value < min || value > max) {
      Fail(fmt::format("{} {} is out of range [{}, {}]", field, value, min, max));
    }
    return value;
  }

 private:
  const std::string& path_;
  std::size_t line_number_;
};

constexpr std::int64_t kMaxId = std::numeric_limits<std::int64_t>::max();
constexpr const char* kSupportedModels = "SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV";

// A COLMAP camera as a polescan camera; params in COLMAP's order and pixel convention.
CameraModel CameraFromColmap(const std::string& model_name, int width, int height, const std::vector<double>& params,
                             const LineContext& at) {
  struct ModelLayout {
    const char* name;
    std::size_t num_params;
    bool one_focal_length;  // f instead of fx fy
    int radial_terms;       // k1 [k2] after the principal point
    bool opencv;            // fx fy cx cy k1 k2 p1 p2 [k3 k4 k5 k6]
  };
  static const ModelLayout kModels[] = {
      {"SIMPLE_PINHOLE", 3, true, 0, false}, {"PINHOLE", 4, false, 0, false}, {"SIMPLE_RADIAL", 4, true, 1, false},
      {"RADIAL", 5, true, 2, false},         {"OPENCV", 8, false, 0, true},   {"FULL_OPENCV", 12, false, 0, true},
  };
  const ModelLayout* layout = nullptr;
  for (const ModelLayout& candidate : kModels) {
    if (model_name == candidate.name) layout = &candidate;
  }
  if (!layout) at.Fail("camera model " + model_name + " is not supported (supported: " + kSupportedModels + ")");
  if (params.size() != layout->num_params) {
    at.Fail(fmt::format("camera model {} takes {} parameters, not {}", model_name, layout->num_params,
                        params.size()));
  }
  CameraModel camera;
  camera.width = width;
  camera.height = height;
  std::size_t next = 0;
  camera.fx = params[next++];
  camera.fy = layout->one_focal_length ? camera.fx : params[next++];
  camera.cx = params[next++] - kColmapPixelShift;
  camera.cy = params[next++] - kColmapPixelShift;
  for (int k = 0; k < layout->radial_terms; ++k) camera.distortion[std::size_t(k)] = params[next++];
  if (layout->opencv) {
    for (std::size_t k = 0; k < 4; ++k) camera.distortion[k] = params[next++];  // k1 k2 p1 p2
    if (next < params.size()) {
      camera.distortion[4] = params[next++];  // k3
      if (params[next] != 0 || params[next + 1] != 0 || params[next + 2] != 0) {
        at.Fail("FULL_OPENCV with k4, k5 or k6 other than 0 (a rational lens model) is not supported");
      }
    }
  }
  if (const std::string why = camera.Validate(); !why.empty()) at.Fail("camera: " + why);
  return camera;
}

std::map<std::int64_t, CameraModel> ReadCameras(const std::string& path) {
  const std::vector<std::string> lines = Lines(path);
  std::map<std::int64_t, CameraModel> cameras;
  for (std::size_t l = 0; l < lines.size(); ++l) {
    if (IsSkipped(lines[l])) continue;
    const LineContext at(path, l);
    const std::vector<std::string> tokens = Tokens(lines[l]);
    if (tokens.size() < 4) at.Fail("expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]");
    const std::int64_t id = at.Integer(tokens[0], "CAMERA_ID", 0, kMaxId);
    const int width = int(at.Integer(tokens[2], "WIDTH", 1, std::numeric_limits<int>::max()));
    const int height = int(at.Integer(tokens[3], "HEIGHT", 1, std::numeric_limits<int>::max()));
    std::vector<double> params;
    for (std::size_t t = 4; t < tokens.size(); ++t) params.push_back(at.Double(tokens[t], "camera parameter"));
    if (!cameras.emplace(id, CameraFromColmap(tokens[1], width, height, params, at)).second) {
      at.Fail("CAMERA_ID " + tokens[0] + " appears twice");
    }
  }
  return cameras;
}

struct ParsedImage {
  std::int64_t id = 0;
  std::size_t points_line = 0;  // index of its POINTS2D line
  ColmapImage image;
  std::vector<bool> in_track;  // per observation: listed by its point's track
};

std::vector<ParsedImage> ReadImages(const std::string& path, const std::map<std::int64_t, CameraModel>& cameras) {
  const std::vector<std::string> lines = Lines(path);
  std::vector<ParsedImage> images;
  std::map<std::int64_t, std::size_t> line_of_id;
  for (std::size_t l = 0; l < lines.size(); ++l) {
    if (IsSkipped(lines[l])) continue;
    const LineContext at(path, l);
    const std::vector<std::string> tokens = Tokens(lines[l]);
    if (tokens.size() != 10) at.Fail("expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
    ParsedImage parsed;
    parsed.id = at.Integer(tokens[0], "IMAGE_ID", 0, kMaxId);
    if (const auto [it, inserted] = line_of_id.emplace(parsed.id, l + 1); !inserted) {
      at.Fail(fmt::format("IMAGE_ID {} appears twice (also on line {})", parsed.id, it->second));
    }
    Eigen::Quaterniond q(at.Double(tokens[1], "QW"), at.Double(tokens[2], "QX"), at.Double(tokens[3], "QY"),
                         at.Double(tokens[4], "QZ"));
    if (!(q.norm() > 1e-12)) at.Fail("the quaternion QW QX QY QZ is zero");
    q.normalize();  // as COLMAP does on reading
    const Eigen::Vector3d t(at.Double(tokens[5], "TX"), at.Double(tokens[6], "TY"), at.Double(tokens[7], "TZ"));
    parsed.image.world_from_camera = Rigid3d(q.toRotationMatrix(), t).Inverse();
    const std::int64_t camera_id = at.Integer(tokens[8], "CAMERA_ID", 0, kMaxId);
    const auto camera = cameras.find(camera_id);
    if (camera == cameras.end()) at.Fail(fmt::format("CAMERA_ID {} is not in {}", camera_id, kCamerasFile));
    parsed.image.camera = camera->second;
    parsed.image.name = tokens[9];

    // The next line is the image's POINTS2D, empty when it has none.
    if (++l == lines.size()) at.Fail("the image has no POINTS2D line after it");
    const LineContext points_at(path, l);
    parsed.points_line = l;
    const std::vector<std::string> values = Tokens(lines[l]);
    if (values.size() % 3 != 0) points_at.Fail("POINTS2D must be triples X Y POINT3D_ID");
    for (std::size_t v = 0; v < values.size(); v += 3) {
      ColmapObservation observation;
      observation.pixel = Eigen::Vector2d(points_at.Double(values[v], "X") - kColmapPixelShift,
                                          points_at.Double(values[v + 1], "Y") - kColmapPixelShift);
      observation.point_id = points_at.Integer(values[v + 2], "POINT3D_ID", kNoColmapPoint, kMaxId);
      parsed.image.observations.push_back(observation);
    }
    parsed.in_track.assign(parsed.image.observations.size(), false);
    images.push_back(std::move(parsed));
  }
  return images;
}

// Reads the points and checks their tracks against the images' POINTS2D, marking the observations listed.
std::vector<ColmapPoint> ReadPoints(const std::string& path, std::vector<ParsedImage>* images) {
  std::map<std::int64_t, std::size_t> image_index;
  for (std::size_t i = 0; i < images->size(); ++i) image_index[(*images)[i].id] = i;
  const std::vector<std::string> lines = Lines(path);
  std::vector<ColmapPoint> points;
  std::map<std::int64_t, std::size_t> line_of_id;
  for (std::size_t l = 0; l < lines.size(); ++l) {
    if (IsSkipped(lines[l])) continue;
    const LineContext at(path, l);
    const std::vector<std::string> tokens = Tokens(lines[l]);
    if (tokens.size() < 8 || (tokens.size() - 8) % 2 != 0) {
      at.Fail("expected POINT3D_ID X Y Z R G B ERROR and (IMAGE_ID POINT2D_IDX) pairs");
    }
    ColmapPoint point;
    point.id = at.Integer(tokens[0], "POINT3D_ID", 0, kMaxId);
    if (const auto [it, inserted] = line_of_id.emplace(point.id, l + 1); !inserted) {
      at.Fail(fmt::format("POINT3D_ID {} appears twice (also on line {})", point.id, it->second));
    }
    point.world = Eigen::Vector3d(at.Double(tokens[1], "X"), at.Double(tokens[2], "Y"), at.Double(tokens[3], "Z"));
    const char* kChannels[] = {"R", "G", "B"};
    for (std::size_t c = 0; c < 3; ++c) point.rgb[c] = std::uint8_t(at.Integer(tokens[4 + c], kChannels[c], 0, 255));
    point.error = at.Double(tokens[7], "ERROR");
    for (std::size_t t = 8; t < tokens.size(); t += 2) {
      const std::int64_t image_id = at.Integer(tokens[t], "IMAGE_ID", 0, kMaxId);
      const std::int64_t index = at.Integer(tokens[t + 1], "POINT2D_IDX", 0, kMaxId);
      const auto image = image_index.find(image_id);
      if (image == image_index.end()) at.Fail(fmt::format("track: IMAGE_ID {} is not in {}", image_id, kImagesFile));
      ParsedImage& parsed = (*images)[image->second];
      if (std::size_t(index) >= parsed.image.observations.size()) {
        at.Fail(fmt::format("track: image {} has no POINT2D_IDX {} (it has {} 2D points)", image_id, index,
                            parsed.image.observations.size()));
      }
      const std::int64_t owner = parsed.image.observations[std::size_t(index)].point_id;
      if (owner != point.id) {
        const std::string has = owner == kNoColmapPoint ? "has POINT3D_ID -1"
                                                        : "belongs to POINT3D_ID " + std::to_string(owner);
        at.Fail(fmt::format("track: 2D point {} of image {} {} in {}", index, image_id, has, kImagesFile));
      }
      if (parsed.in_track[std::size_t(index)]) {
        at.Fail(fmt::format("track: 2D point {} of image {} is listed twice", index, image_id));
      }
      parsed.in_track[std::size_t(index)] = true;
    }
    points.push_back(point);
  }
  return points;
}

}  // namespace

void WriteColmapTextModel(const std::string& folder, const ColmapModel& model) {
  namespace fs = std::filesystem;
  Require(!folder.empty(), "the folder of the COLMAP model is empty");
  CheckWritable(folder, model);
  const std::pair<const char*, std::string> files[] = {
      {kCamerasFile, CamerasText(model)}, {kImagesFile, ImagesText(model)}, {kPointsFile, PointsText(model)}};

  std::error_code error;
  fs::create_directories(folder, error);
  if (!fs::is_directory(folder)) {
    throw InputError::At(folder, "", "cannot create the output folder" + (error ? ": " + error.message() : ""));
  }
  // All three complete under temporary names before any takes its final name.
  std::vector<std::unique_ptr<AtomicOutput>> outputs;
  for (const auto& [name, contents] : files) {
    outputs.push_back(std::make_unique<AtomicOutput>((fs::path(folder) / name).string()));
    WriteTemporary(*outputs.back(), contents);
  }
  for (const std::unique_ptr<AtomicOutput>& output : outputs) output->Commit();
}

ColmapModel ReadColmapTextModel(const std::string& folder) {
  namespace fs = std::filesystem;
  const std::string images_path = (fs::path(folder) / kImagesFile).string();
  const std::map<std::int64_t, CameraModel> cameras = ReadCameras((fs::path(folder) / kCamerasFile).string());
  std::vector<ParsedImage> images = ReadImages(images_path, cameras);
  std::vector<ColmapPoint> points = ReadPoints((fs::path(folder) / kPointsFile).string(), &images);

  // Every observation of a point must be in that point's track.
  std::set<std::int64_t> point_ids;
  for (const ColmapPoint& point : points) point_ids.insert(point.id);
  for (const ParsedImage& parsed : images) {
    const LineContext at(images_path, parsed.points_line);
    for (std::size_t k = 0; k < parsed.image.observations.size(); ++k) {
      const std::int64_t point_id = parsed.image.observations[k].point_id;
      if (point_id == kNoColmapPoint) continue;
      if (point_ids.count(point_id) == 0) {
        at.Fail(fmt::format("2D point {} refers to POINT3D_ID {}, which is not in {}", k, point_id, kPointsFile));
      }
      if (!parsed.in_track[k]) {
        at.Fail(fmt::format("2D point {} of POINT3D_ID {} is missing from that point's track in {}", k, point_id,
                            kPointsFile));
      }
    }
  }

  std::sort(images.begin(), images.end(), [](const ParsedImage& a, const ParsedImage& b) { return a.id < b.id; });
  std::sort(points.begin(), points.end(), [](const ColmapPoint& a, const ColmapPoint& b) { return a.id < b.id; });
  ColmapModel model;
  for (ParsedImage& parsed : images) model.images.push_back(std::move(parsed.image));
  model.points = std::move(points);
  return model;
}

}  // namespace polescan
