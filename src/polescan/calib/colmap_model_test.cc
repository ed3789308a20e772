#include "polescan/calib/colmap_model.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "polescan/util/atomic_file.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;
using testing::ErrorOf;
using testing::FreshDir;

CameraModel Lens(double fx, double fy, double cx, double cy, const std::array<double, 5>& distortion) {
  CameraModel camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = fx;
  camera.fy = fy;
  camera.cx = cx;
  camera.cy = cy;
  camera.distortion = distortion;
  return camera;
}

Rigid3d Pose(double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& centre) {
  return Rigid3d(Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(), centre);
}

// Three images: cam-a with k3 = 0 (OPENCV), cam-b with k3 != 0 (FULL_OPENCV),
// cam-c without distortion or observations, its pose a quarter turn about +Z
// with the camera centre at (100, 0, 0). Points: ids out of order, track
// lengths 2, 1 and 0, and an observation of no point.
ColmapModel ThreeImageModel() {
  ColmapModel model;
  model.images.push_back({"cam-a", Lens(811.25, 809.5, 319.5, 239.5, {-0.21, 0.09, 0.0007, -0.0004, 0}),
                          Pose(2.4, {0.3, -0.9, 0.1}, {1183.7, 217.4, 1250.0}), {}});
  model.images.push_back({"cam-b", Lens(1495.4, 1495.1, 301.123456789, 250.987654321, {-0.1, 0.02, 0, 0.001, -0.004}),
                          Pose(-1.3, {0.1, 0.2, 1.0}, {-920.4, -769.9, 612.25}), {}});
  model.images.push_back(
      {"cam-c", Lens(700, 700, 320, 240, {0, 0, 0, 0, 0}), Pose(M_PI / 2, {0, 0, 1}, {100, 0, 0}), {}});
  model.points = {
      {42, {10.5, -20.25, 1000.125}, {255, 128, 0}, 0.31},
      {7, {-300, 150.0001, 1799.9}, {1, 2, 3}, 1.0 / 3.0},
      {8, {0.1, 0.2, 0.3}, {0, 0, 0}, -1},  // seen by no image
  };
  model.images[0].observations = {{{0, 0}, 42}, {{12.375, 470.0625}, kNoColmapPoint}, {{639.4, 0.6}, 7}};
  model.images[1].observations = {{{101.000001, 99.999999}, 42}};
  return model;
}

void ExpectSameCamera(const CameraModel& a, const CameraModel& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.fx, b.fx);
  EXPECT_EQ(a.fy, b.fy);
  // +0.5 on writing and -0.5 on reading may round in the last bit.
  EXPECT_NEAR(a.cx, b.cx, 1e-12);
  EXPECT_NEAR(a.cy, b.cy, 1e-12);
  EXPECT_EQ(a.skew, b.skew);
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(a.distortion[k], b.distortion[k]) << "coefficient " << k;
}

void ExpectSameModel(const ColmapModel& a, const ColmapModel& b) {
  ASSERT_EQ(a.images.size(), b.images.size());
  for (std::size_t i = 0; i < a.images.size(); ++i) {
    SCOPED_TRACE(a.images[i].name);
    const ColmapImage &x = a.images[i], &y = b.images[i];
    EXPECT_EQ(x.name, y.name);
    ExpectSameCamera(x.camera, y.camera);
    // Through the quaternion and camera_from_world = world_from_camera^-1 and back: a few ulp of the
    // rotation's entries, and of the translation's length (about 4e-12 mm at 3.5 m, so relative).
    const Rigid3d &p = x.world_from_camera, &q = y.world_from_camera;
    EXPECT_LE((p.rotation - q.rotation).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LE((p.translation - q.translation).norm(), 1e-12 * std::max(1.0, p.translation.norm()));
    ASSERT_EQ(x.observations.size(), y.observations.size());
    for (std::size_t k = 0; k < x.observations.size(); ++k) {
      EXPECT_LE((x.observations[k].pixel - y.observations[k].pixel).cwiseAbs().maxCoeff(), 1e-12) << k;
      EXPECT_EQ(x.observations[k].point_id, y.observations[k].point_id) << k;
    }
  }
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t p = 0; p < a.points.size(); ++p) {
    EXPECT_EQ(a.points[p].id, b.points[p].id);
    EXPECT_EQ(a.points[p].world, b.points[p].world);
    EXPECT_EQ(a.points[p].rgb, b.points[p].rgb);
    EXPECT_EQ(a.points[p].error, b.points[p].error);
  }
}

std::vector<std::string> FileLines(const fs::path& path) {
  std::istringstream in(ReadFileToString(path.string()));
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> Split(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> tokens;
  for (std::string token; in >> token;) tokens.push_back(token);
  return tokens;
}

// Replaces line `number` (1-based) of a file by edit(line).
void EditLine(const fs::path& path, std::size_t number, const std::function<std::string(const std::string&)>& edit) {
  std::vector<std::string> lines = FileLines(path);
  ASSERT_LE(number, lines.size()) << path;
  lines[number - 1] = edit(lines[number - 1]);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  for (const std::string& line : lines) out << line << "\n";
}

TEST(ColmapTextModel, RoundTripsPosesIntrinsicsAndObservations) {
  const fs::path dir = FreshDir("colmap", "round_trip");
  const ColmapModel model = ThreeImageModel();
  WriteColmapTextModel(dir.string(), model);
  const ColmapModel back = ReadColmapTextModel(dir.string());
  // The points come back in increasing id.
  ColmapModel expected = model;
  std::sort(expected.points.begin(), expected.points.end(),
            [](const ColmapPoint& a, const ColmapPoint& b) { return a.id < b.id; });
  ExpectSameModel(expected, back);
}

TEST(ColmapTextModel, WritesColmapsConventions) {
  const fs::path dir = FreshDir("colmap", "conventions");
  WriteColmapTextModel(dir.string(), ThreeImageModel());

  const std::vector<std::string> cameras = FileLines(dir / "cameras.txt");
  ASSERT_EQ(cameras.size(), 6u);
  EXPECT_EQ(cameras[0], "# Camera list with one line of data per camera:");
  EXPECT_EQ(cameras[2], "# Number of cameras: 3");
  // cam-a: OPENCV, principal point shifted to COLMAP's pixel centres.
  EXPECT_EQ(cameras[3], "1 OPENCV 640 480 811.25 809.5 320 240 -0.20999999999999999 0.089999999999999997 "
                        "0.00069999999999999999 -0.00040000000000000002");
  const std::vector<std::string> b = Split(cameras[4]);
  ASSERT_EQ(b.size(), 16u);
  EXPECT_EQ(b[0], "2");
  EXPECT_EQ(b[1], "FULL_OPENCV");
  EXPECT_EQ(std::stod(b[6]), 301.123456789 + 0.5);
  EXPECT_EQ(std::stod(b[12]), -0.004);  // k3
  EXPECT_EQ(b[13] + b[14] + b[15], "000");  // k4 k5 k6
  EXPECT_EQ(Split(cameras[5])[1], "OPENCV");

  const std::vector<std::string> images = FileLines(dir / "images.txt");
  ASSERT_EQ(images.size(), 10u);
  EXPECT_EQ(images[3], "# Number of images: 3, mean observations per image: 1");
  // cam-a's pixel (0, 0) is COLMAP's (0.5, 0.5); its second 2D point has no 3D point.
  EXPECT_EQ(images[5].substr(0, 30), "0.5 0.5 42 12.875 470.5625 -1 ");
  // cam-c: camera_from_world turns -90 degrees about +Z, q = (cos 45, 0, 0, -sin 45),
  // and t = -R * (100, 0, 0) = (0, 100, 0).
  const std::vector<std::string> c = Split(images[8]);
  ASSERT_EQ(c.size(), 10u);
  const double expected[] = {std::sqrt(0.5), 0, 0, -std::sqrt(0.5), 0, 100, 0};
  for (std::size_t k = 0; k < 7; ++k) EXPECT_NEAR(std::stod(c[k + 1]), expected[k], 1e-14) << "field " << k + 1;
  EXPECT_EQ(c[0], "3");
  EXPECT_EQ(c[8], "3");
  EXPECT_EQ(c[9], "cam-c");
  EXPECT_EQ(images[9], "");  // cam-c has no 2D points

  const std::vector<std::string> points = FileLines(dir / "points3D.txt");
  ASSERT_EQ(points.size(), 6u);
  EXPECT_EQ(points[2], "# Number of points: 3, mean track length: 1");
  // Tracks as (IMAGE_ID, POINT2D_IDX), in the model's point order.
  EXPECT_EQ(points[3], "42 10.5 -20.25 1000.125 255 128 0 0.31 1 0 2 0");
  EXPECT_EQ(points[4], "7 -300 150.0001 1799.9000000000001 1 2 3 0.33333333333333331 1 2");
  EXPECT_EQ(points[5], "8 0.10000000000000001 0.20000000000000001 0.29999999999999999 0 0 0 -1");
}

TEST(ColmapTextModel, SameModelSameBytesAndNoTemporariesLeft) {
  const fs::path first = FreshDir("colmap", "bytes_first");
  const fs::path second = FreshDir("colmap", "bytes_second") / "created" / "on demand";
  WriteColmapTextModel(first.string(), ThreeImageModel());
  WriteColmapTextModel(second.string(), ThreeImageModel());
  for (const char* name : {"cameras.txt", "images.txt", "points3D.txt"}) {
    EXPECT_EQ(ReadFileToString((first / name).string()), ReadFileToString((second / name).string())) << name;
  }
  // Writing over an existing model replaces it with the same bytes.
  const std::string images_before = ReadFileToString((first / "images.txt").string());
  WriteColmapTextModel(first.string(), ThreeImageModel());
  EXPECT_EQ(ReadFileToString((first / "images.txt").string()), images_before);
  std::vector<std::string> names;
  for (const fs::directory_entry& entry : fs::directory_iterator(first)) names.push_back(entry.path().filename());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"cameras.txt", "images.txt", "points3D.txt"}));
}

TEST(ColmapTextModel, SkewIsRefusedNamingTheImageAndNothingIsWritten) {
  const fs::path dir = FreshDir("colmap", "skew");
  WriteColmapTextModel(dir.string(), ThreeImageModel());
  const std::string before = ReadFileToString((dir / "cameras.txt").string());
  ColmapModel model = ThreeImageModel();
  model.images[1].camera.skew = 0.25;
  model.images[1].camera.fx = 1000;  // a change that must not reach the files
  const std::string error = ErrorOf([&] { WriteColmapTextModel(dir.string(), model); });
  EXPECT_NE(error.find("image cam-b: camera skew 0.25 px"), std::string::npos) << error;
  EXPECT_THROW(WriteColmapTextModel(dir.string(), model), InputError);
  EXPECT_EQ(ReadFileToString((dir / "cameras.txt").string()), before);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 3);
  // Into a new folder: the folder is not even created.
  EXPECT_THROW(WriteColmapTextModel((dir / "new").string(), model), InputError);
  EXPECT_FALSE(fs::exists(dir / "new"));
}

TEST(ColmapTextModel, UnwritableModelsAreInputErrors) {
  const std::string dir = (FreshDir("colmap", "unwritable") / "model").string();
  const auto error_with = [&](const std::function<void(ColmapModel*)>& change) {
    ColmapModel model = ThreeImageModel();
    change(&model);
    return ErrorOf([&] { WriteColmapTextModel(dir, model); });
  };
  EXPECT_NE(error_with([](ColmapModel* m) { m->images[2].name = "cam a"; }).find("whitespace"), std::string::npos);
  EXPECT_NE(error_with([](ColmapModel* m) { m->images[2].name = "cam-a"; }).find("image cam-a: the name is also"),
            std::string::npos);
  EXPECT_NE(error_with([](ColmapModel* m) { m->images[0].observations[1].point_id = 9; })
                .find("image cam-a: observation 1: point_id 9 is not a point"),
            std::string::npos);
  EXPECT_NE(error_with([](ColmapModel* m) { m->points[2].id = 7; }).find("point 7: the id is used twice"),
            std::string::npos);
  EXPECT_NE(error_with([](ColmapModel* m) { m->images[1].world_from_camera.rotation(0, 0) += 0.01; })
                .find("image cam-b: world_from_camera"),
            std::string::npos);
  EXPECT_NE(error_with([](ColmapModel* m) { m->images[0].camera.fy = 0; }).find("image cam-a: camera: focal"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir));
}

TEST(ColmapTextModel, ReadsModelsAsColmapWritesThem) {
  const fs::path dir = FreshDir("colmap", "colmap_written");
  // Cameras shared by images, ids in any order, CRLF line ends, unnormalised
  // quaternions, an empty POINTS2D line, tracks of length 2 and 1.
  std::ofstream(dir / "cameras.txt") << "# Camera list with one line of data per camera:\n"
                                        "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
                                        "# Number of cameras: 4\n"
                                        "1 SIMPLE_PINHOLE 3072 2304 2559.81 1536 1152\n"
                                        "2 PINHOLE 640 480 800 810 320.5 240.25\n"
                                        "\n"
                                        "3 SIMPLE_RADIAL 1000 800 900 500 400 -0.05\n"
                                        "7 RADIAL 1000 800 900 500 400 -0.05 0.01\n";
  std::ofstream(dir / "images.txt") << "# Image list with two lines of data per image:\r\n"
                                       "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\r\n"
                                       "#   POINTS2D[] as (X, Y, POINT3D_ID)\r\n"
                                       "# Number of images: 5, mean observations per image: 0.6\r\n"
                                       "5 1 0 0 0 10 20 30 3 left.png\r\n"
                                       "100.5 200.5 4 0.5 0.5 -1\r\n"
                                       "2 0.5 0.5 0.5 0.5 0 0 0 7 right.png\r\n"
                                       "\r\n"
                                       "9 2 0 0 0 0 0 5 1 top.png\r\n"
                                       "300.5  400.5 4 10 10 8 \r\n"
                                       "11 1 0 0 0 0 0 0 1 top2.png\r\n"
                                       "\r\n"
                                       "3 1 0 0 0 0 0 0 2 front.png\r\n"
                                       "\r\n";
  std::ofstream(dir / "points3D.txt") << "# 3D point list with one line of data per point:\n"
                                         "8 1 2 3 255 0 10 0.25 9 1\n"
                                         "4 -1.5 2.5 1000 1 2 3 0.5 5 0 9 0\n";
  const ColmapModel model = ReadColmapTextModel(dir.string());
  ASSERT_EQ(model.images.size(), 5u);
  std::vector<std::string> names;
  for (const ColmapImage& image : model.images) names.push_back(image.name);
  EXPECT_EQ(names, (std::vector<std::string>{"right.png", "front.png", "left.png", "top.png", "top2.png"}));

  const ColmapImage &right = model.images[0], &front = model.images[1], &left = model.images[2],
                    &top = model.images[3];
  ExpectSameCamera(right.camera, [] {
    CameraModel c = Lens(900, 900, 499.5, 399.5, {-0.05, 0.01, 0, 0, 0});
    c.width = 1000;
    c.height = 800;
    return c;
  }());
  ExpectSameCamera(front.camera, Lens(800, 810, 320, 239.75, {0, 0, 0, 0, 0}));
  EXPECT_EQ(left.camera.fx, 900);
  EXPECT_EQ(left.camera.fy, 900);
  EXPECT_EQ(left.camera.distortion, (std::array<double, 5>{-0.05, 0, 0, 0, 0}));
  EXPECT_EQ(top.camera.fy, 2559.81);
  EXPECT_EQ(top.camera.cx, 1535.5);
  EXPECT_EQ(top.camera.width, 3072);
  ExpectSameCamera(model.images[4].camera, top.camera);

  // q = (0.5, 0.5, 0.5, 0.5) turns x to y to z: the camera's y axis is the world's x.
  EXPECT_LE((right.world_from_camera * Eigen::Vector3d(0, 1, 0) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
  EXPECT_EQ(left.world_from_camera.translation, Eigen::Vector3d(-10, -20, -30));
  EXPECT_LE((top.world_from_camera.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-15);  // q = (2, 0, 0, 0)
  EXPECT_EQ(top.world_from_camera.translation, Eigen::Vector3d(0, 0, -5));

  ASSERT_EQ(left.observations.size(), 2u);
  EXPECT_EQ(left.observations[1].pixel, Eigen::Vector2d(0, 0));
  EXPECT_EQ(left.observations[1].point_id, kNoColmapPoint);
  ASSERT_EQ(top.observations.size(), 2u);
  EXPECT_EQ(top.observations[0].pixel, Eigen::Vector2d(300, 400));
  EXPECT_EQ(top.observations[0].point_id, 4);
  EXPECT_EQ(top.observations[1].point_id, 8);
  EXPECT_TRUE(right.observations.empty());

  ASSERT_EQ(model.points.size(), 2u);
  EXPECT_EQ(model.points[0].id, 4);
  EXPECT_EQ(model.points[0].world, Eigen::Vector3d(-1.5, 2.5, 1000));
  EXPECT_EQ(model.points[0].rgb, (std::array<std::uint8_t, 3>{1, 2, 3}));
  EXPECT_EQ(model.points[1].id, 8);
  EXPECT_EQ(model.points[1].error, 0.25);
}

using LineEdit = std::function<std::string(const std::string&)>;

std::string Joined(const std::vector<std::string>& tokens) {
  std::string out;
  for (const std::string& token : tokens) out += (out.empty() ? "" : " ") + token;
  return out;
}

// Edits of a line: token `index` replaced, only the first `count` tokens kept, `text` appended, two edits.
LineEdit Replace(std::size_t index, const std::string& value) {
  return [=](const std::string& line) {
    std::vector<std::string> tokens = Split(line);
    tokens.at(index) = value;
    return Joined(tokens);
  };
}
LineEdit Keep(std::size_t count) {
  return [=](const std::string& line) {
    std::vector<std::string> tokens = Split(line);
    tokens.resize(count);
    return Joined(tokens);
  };
}
LineEdit Append(const std::string& text) {
  return [=](const std::string& line) { return line + text; };
}
LineEdit Then(const LineEdit& first, const LineEdit& second) {
  return [=](const std::string& line) { return second(first(line)); };
}

// Line numbers of the model ThreeImageModel writes: cameras.txt 4-6 (cam-a,
// cam-b, cam-c); images.txt 5/6, 7/8, 9/10 (image line, POINTS2D line);
// points3D.txt 4-6 (points 42, 7, 8).
struct Malformation {
  const char* file;
  std::size_t line;
  LineEdit edit;
  const char* problem;  // expected after "<file>: line N: "
};

TEST(ColmapTextModel, MalformedFilesNameFileAndLine) {
  const std::vector<Malformation> cases = {
      {"cameras.txt", 4, Replace(1, "OPENCV_FISHEYE"), "camera model OPENCV_FISHEYE is not supported"},
      {"cameras.txt", 4, Replace(1, "NO_SUCH_MODEL"), "camera model NO_SUCH_MODEL is not supported"},
      {"cameras.txt", 5, Keep(8), "camera model FULL_OPENCV takes 12 parameters, not 4"},
      {"cameras.txt", 5, Replace(14, "0.1"), "FULL_OPENCV with k4, k5 or k6"},
      {"cameras.txt", 6, Replace(3, "x"), "HEIGHT \"x\" is not an integer"},
      {"cameras.txt", 6, Replace(4, "-700"), "camera: focal lengths"},
      {"cameras.txt", 6, Replace(0, "1"), "CAMERA_ID 1 appears twice"},
      {"images.txt", 7, Keep(9), "expected IMAGE_ID QW QX"},
      {"images.txt", 7, Replace(0, "1"), "IMAGE_ID 1 appears twice (also on line 5)"},
      {"images.txt", 9, Replace(8, "9"), "CAMERA_ID 9 is not in cameras.txt"},
      {"images.txt", 9, Replace(5, "nan"), "TX \"nan\" is not a finite number"},
      {"images.txt", 9, Then(Replace(1, "0"), Replace(4, "0")), "the quaternion QW QX QY QZ is zero"},
      {"images.txt", 6, Append(" 1.5"), "POINTS2D must be triples"},
      {"images.txt", 6, Replace(5, "999"), "2D point 1 refers to POINT3D_ID 999, which is not in points3D.txt"},
      {"images.txt", 6, Replace(5, "-2"), "POINT3D_ID -2 is out of range"},
      {"points3D.txt", 4, Replace(8, "7"), "track: IMAGE_ID 7 is not in images.txt"},
      {"points3D.txt", 4, Replace(9, "3"), "track: image 1 has no POINT2D_IDX 3 (it has 3 2D points)"},
      {"points3D.txt", 4, Replace(9, "2"), "track: 2D point 2 of image 1 belongs to POINT3D_ID 7 in images.txt"},
      {"points3D.txt", 4, Replace(9, "1"), "track: 2D point 1 of image 1 has POINT3D_ID -1"},
      {"points3D.txt", 4, Append(" 1 0"), "track: 2D point 0 of image 1 is listed twice"},
      {"points3D.txt", 4, Append(" 1"), "expected POINT3D_ID X Y Z"},
      {"points3D.txt", 4, Replace(4, "300"), "R 300 is out of range [0, 255]"},
      {"points3D.txt", 6, Replace(0, "42"), "POINT3D_ID 42 appears twice (also on line 4)"},
      {"points3D.txt", 6, Replace(3, "0.3x"), "Z \"0.3x\" is not a finite number"},
      // A track that leaves out one of its point's observations: the error names that image's POINTS2D line.
      {"points3D.txt", 4, Keep(10), nullptr},
  };
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const Malformation& m = cases[c];
    SCOPED_TRACE(std::string(m.file) + " line " + std::to_string(m.line) + ", case " + std::to_string(c));
    const fs::path dir = FreshDir("colmap", "malformed_" + std::to_string(c));
    WriteColmapTextModel(dir.string(), ThreeImageModel());
    EditLine(dir / m.file, m.line, m.edit);
    const std::string error = ErrorOf([&] { ReadColmapTextModel(dir.string()); });
    const std::string expected =
        m.problem ? (dir / m.file).string() + ": line " + std::to_string(m.line) + ": " + m.problem
                  : (dir / "images.txt").string() +
                        ": line 8: 2D point 0 of POINT3D_ID 42 is missing from that point's track in points3D.txt";
    EXPECT_EQ(error.substr(0, expected.size()), expected) << error;
    EXPECT_THROW(ReadColmapTextModel(dir.string()), InputError);
  }
}

TEST(ColmapTextModel, MissingAndTruncatedFiles) {
  const fs::path dir = FreshDir("colmap", "truncated");
  WriteColmapTextModel(dir.string(), ThreeImageModel());
  // images.txt without cam-c's (empty) POINTS2D line.
  std::vector<std::string> lines = FileLines(dir / "images.txt");
  lines.pop_back();
  {
    std::ofstream out(dir / "images.txt", std::ios::binary | std::ios::trunc);
    for (const std::string& line : lines) out << line << "\n";
  }
  EXPECT_EQ(ErrorOf([&] { ReadColmapTextModel(dir.string()); }),
            (dir / "images.txt").string() + ": line 9: the image has no POINTS2D line after it");
  WriteColmapTextModel(dir.string(), ThreeImageModel());
  fs::remove(dir / "points3D.txt");
  EXPECT_EQ(ErrorOf([&] { ReadColmapTextModel(dir.string()); }),
            (dir / "points3D.txt").string() + ": cannot open for reading");
}

}  // namespace
}  // namespace polescan
