// The COLMAP text export through COLMAP itself: a model of the paper's 12
// rangefinders (the nominal poses of datasets/rigs/yamauchi2007.json) and 300
// targets on a body-sized cylinder, each a track of 2 or 3 of the cameras that
// face it, is converted by `colmap model_converter` to COLMAP's binary model
// and back to text, then read again: every pose, lens, point and track must
// survive. colmap exits 0 even when it fails, so the outputs are checked, not
// its exit status. colmap missing from PATH is a failure, not a skip: the
// setup script installs it.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <tuple>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "polescan/calib/colmap_model.h"
#include "polescan/rig/rig.h"
#include "polescan/util/atomic_file.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;

constexpr int kTargets = 300;

std::string FindOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::istringstream folders(path ? path : "");
  for (std::string folder; std::getline(folders, folder, ':');) {
    const fs::path candidate = fs::path(folder.empty() ? "." : folder) / program;
    if (fs::is_regular_file(candidate) && ::access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  return "";
}

std::string ShellQuoted(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// Runs `colmap model_converter` and returns what it printed.
std::string ConvertModel(const std::string& colmap, const fs::path& input, const fs::path& output,
                         const std::string& type, const fs::path& log) {
  const std::string command = ShellQuoted(colmap) + " model_converter --log_to_stderr 1 --input_path " +
                              ShellQuoted(input.string()) + " --output_path " + ShellQuoted(output.string()) +
                              " --output_type " + type + " > " + ShellQuoted(log.string()) + " 2>&1";
  const int status = std::system(command.c_str());
  return "status " + std::to_string(status) + ", output:\n" + ReadFileToString(log.string());
}

// The lines of a file that are not comments, sorted.
std::vector<std::string> SortedDataLines(const fs::path& path) {
  std::istringstream in(ReadFileToString(path.string()));
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] != '#') lines.push_back(line);
  }
  std::sort(lines.begin(), lines.end());
  return lines;
}

// The angle of a^T b, accurate near zero (acos of the trace is not, below ~1e-8 rad).
double AngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

// The rig's cameras at their nominal poses. Each lens is made a little
// different, so that cameras swapped between images would show, and every
// third gets tangential terms and k3, so that FULL_OPENCV crosses COLMAP too.
// Targets spread through a cylinder of radius 250 mm about the rig's centre
// from 100 to 1900 mm high (the subject's volume), each observed, at its
// projection, by the 2 or 3 nearest cameras that see it; ids with gaps.
ColmapModel RigModel(const Rig& rig) {
  ColmapModel model;
  for (std::size_t r = 0; r < rig.rangefinders.size(); ++r) {
    const Rangefinder& rangefinder = rig.rangefinders[r];
    CameraModel camera = rangefinder.camera;
    camera.fx += 0.37 * double(r);
    camera.fy -= 0.21 * double(r);
    camera.cx += 0.113 * double(r);
    camera.cy -= 0.071 * double(r);
    if (r % 3 == 1) {
      camera.distortion[2] = 0.0012;
      camera.distortion[3] = -0.0007;
      camera.distortion[4] = -0.013 - 0.001 * double(r);
    }
    model.images.push_back({rangefinder.id, camera, rangefinder.world_from_camera, {}});
    // A 2D point of no target.
    model.images.back().observations.push_back({Eigen::Vector2d(5.25, 7.75 + double(r)), kNoColmapPoint});
  }
  const double golden_angle = M_PI * (3 - std::sqrt(5.0));
  for (int k = 0; int(model.points.size()) < kTargets && k < 20 * kTargets; ++k) {
    const double angle = golden_angle * k, radius = 250 * std::sqrt(std::fmod(0.754877666 * k, 1.0));
    const Eigen::Vector3d world(radius * std::cos(angle), radius * std::sin(angle),
                                100 + 1800 * std::fmod(0.569840291 * k, 1.0));
    // (distance to the camera, image index, pixel) of every camera that sees the target
    std::vector<std::tuple<double, std::size_t, Eigen::Vector2d>> views;
    for (std::size_t i = 0; i < model.images.size(); ++i) {
      const ColmapImage& image = model.images[i];
      const Eigen::Vector3d in_camera = image.world_from_camera.Inverse() * world;
      if (in_camera.z() <= 0) continue;
      const Eigen::Vector2d pixel = image.camera.Project(in_camera);
      if (image.camera.Contains(pixel)) views.emplace_back(in_camera.norm(), i, pixel);
    }
    const std::size_t track_length = 2 + model.points.size() % 2;
    if (views.size() < track_length) continue;
    std::sort(views.begin(), views.end(), [](const auto& a, const auto& b) { return std::get<0>(a) < std::get<0>(b); });
    views.resize(track_length);  // the nearest cameras
    const std::int64_t id = 3 + 7 * std::int64_t(model.points.size());
    const auto n = std::uint8_t(model.points.size() % 256);
    model.points.push_back({id, world, {n, std::uint8_t(255 - n), std::uint8_t(k % 7)}, 0.05 + 0.001 * k});
    for (const auto& [distance, i, pixel] : views) model.images[i].observations.push_back({pixel, id});
  }
  return model;
}

TEST(ColmapRoundTrip, RigModelSurvivesColmapsBinaryFormat) {
  const std::string colmap = FindOnPath("colmap");
  ASSERT_FALSE(colmap.empty()) << "colmap is not on PATH, so the export cannot be checked against COLMAP; "
                                  "scripts/setup installs it (Debian package colmap)";
  const Rig rig = LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json");
  ASSERT_EQ(rig.rangefinders.size(), 12u);
  const ColmapModel model = RigModel(rig);
  ASSERT_EQ(model.points.size(), std::size_t(kTargets));
  std::size_t observations = 0;
  for (const ColmapImage& image : model.images) observations += image.observations.size() - 1;
  EXPECT_EQ(observations, 5u * kTargets / 2);  // tracks of 2 and 3, alternately

  const fs::path work = testing::FreshDir("colmap", "roundtrip");
  const fs::path text = work / "text", binary = work / "binary", text_again = work / "text-again";
  fs::create_directories(binary);  // model_converter does not create its output folder
  fs::create_directories(text_again);
  WriteColmapTextModel(text.string(), model);

  const std::string to_binary = ConvertModel(colmap, text, binary, "BIN", work / "to-binary.log");
  for (const char* name : {"cameras.bin", "images.bin", "points3D.bin"}) {
    ASSERT_TRUE(fs::is_regular_file(binary / name)) << name << " missing; colmap " << to_binary;
    ASSERT_GT(fs::file_size(binary / name), 0u) << name << " is empty; colmap " << to_binary;
  }
  const std::string to_text = ConvertModel(colmap, binary, text_again, "TXT", work / "to-text.log");
  for (const char* name : {"cameras.txt", "images.txt", "points3D.txt"}) {
    ASSERT_TRUE(fs::is_regular_file(text_again / name)) << name << " missing; colmap " << to_text;
  }
  const ColmapModel back = ReadColmapTextModel(text_again.string());

  // COLMAP 3.8 writes the very data lines the export wrote (17 significant
  // digits, as its own writer), though not necessarily in the same order.
  for (const char* name : {"cameras.txt", "images.txt", "points3D.txt"}) {
    EXPECT_EQ(SortedDataLines(text_again / name), SortedDataLines(text / name)) << name;
  }

  // COLMAP kept the camera models it was given.
  int full_opencv = 0, opencv = 0;
  std::istringstream cameras(ReadFileToString((text_again / "cameras.txt").string()));
  for (std::string line; std::getline(cameras, line);) {
    full_opencv += line.find(" FULL_OPENCV ") != std::string::npos;
    opencv += line.find(" OPENCV ") != std::string::npos;
  }
  EXPECT_EQ(full_opencv, 4);
  EXPECT_EQ(opencv, 8);

  ASSERT_EQ(back.images.size(), model.images.size());
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    const ColmapImage &sent = model.images[i], &got = back.images[i];
    SCOPED_TRACE(sent.name);
    EXPECT_EQ(got.name, sent.name);
    EXPECT_LE(AngleBetween(got.world_from_camera.rotation, sent.world_from_camera.rotation), 1e-9);
    EXPECT_LE((got.world_from_camera.translation - sent.world_from_camera.translation).norm(), 1e-6);  // centre, mm
    EXPECT_EQ(got.camera.width, sent.camera.width);
    EXPECT_EQ(got.camera.height, sent.camera.height);
    // 17 digits carry every double through COLMAP's parser and back exactly;
    // only the principal point's half-pixel shift may round.
    EXPECT_EQ(got.camera.fx, sent.camera.fx);
    EXPECT_EQ(got.camera.fy, sent.camera.fy);
    EXPECT_NEAR(got.camera.cx, sent.camera.cx, 1e-12);
    EXPECT_NEAR(got.camera.cy, sent.camera.cy, 1e-12);
    EXPECT_EQ(got.camera.distortion, sent.camera.distortion);
    ASSERT_EQ(got.observations.size(), sent.observations.size());
    for (std::size_t k = 0; k < sent.observations.size(); ++k) {
      EXPECT_LE((got.observations[k].pixel - sent.observations[k].pixel).cwiseAbs().maxCoeff(), 1e-12) << k;
      EXPECT_EQ(got.observations[k].point_id, sent.observations[k].point_id) << k;
    }
  }
  // Points in increasing id, as written; their tracks were checked against the
  // POINTS2D lines by the reader, and the observations above.
  ASSERT_EQ(back.points.size(), model.points.size());
  for (std::size_t p = 0; p < model.points.size(); ++p) {
    EXPECT_EQ(back.points[p].id, model.points[p].id);
    EXPECT_EQ(back.points[p].world, model.points[p].world) << model.points[p].id;
    EXPECT_EQ(back.points[p].rgb, model.points[p].rgb) << model.points[p].id;
    EXPECT_EQ(back.points[p].error, model.points[p].error) << model.points[p].id;
  }
}

}  // namespace
}  // namespace polescan
