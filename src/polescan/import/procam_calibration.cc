#include "polescan/import/procam_calibration.h"

#include <cmath>
#include <filesystem>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "polescan/util/error.h"

namespace polescan {

bool ProcamCalibrationOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (translation_unit != "mm" && translation_unit != "cm" && translation_unit != "m") {
    return fail("--translation-unit \"" + translation_unit + "\" is not mm, cm or m");
  }
  if (rt_direction != "camera-to-projector" && rt_direction != "projector-to-camera") {
    return fail("--rt-direction \"" + rt_direction + "\" is not camera-to-projector or projector-to-camera");
  }
  for (const auto& [key, flag] : {std::pair<const std::string*, const char*>{&keys.camera_matrix, "--cam-int-key"},
                                  {&keys.camera_distortion, "--cam-dist-key"}, {&keys.projector_matrix, "--proj-int-key"},
                                  {&keys.projector_distortion, "--proj-dist-key"}, {&keys.rotation, "--rotation-key"},
                                  {&keys.translation, "--translation-key"}}) {
    if (key->empty()) return fail(std::string(flag) + " must not be empty");
  }
  return true;
}

namespace {

// A matrix entry: its rows, columns and values (row-major).
struct Entry {
  int rows = 0, cols = 0;
  std::vector<double> values;
  std::string Shape() const { return std::to_string(rows) + " x " + std::to_string(cols); }
};

class OpenCvCalibrationFile {
 public:
  explicit OpenCvCalibrationFile(const std::string& path) : path_(path) {
    std::error_code error;
    if (!std::filesystem::is_regular_file(path, error)) throw InputError::At(path, "", "calibration file does not exist");
    try {
      storage_.open(path, cv::FileStorage::READ);
    } catch (const cv::Exception& e) {
      throw InputError::At(path, "", "not an OpenCV FileStorage file (XML, YAML or JSON): " + Oneline(e.msg));
    }
    if (!storage_.isOpened()) throw InputError::At(path, "", "not an OpenCV FileStorage file (XML, YAML or JSON)");
  }

  bool Has(const std::string& key) const { return !storage_[key].empty() && !storage_[key].isNone(); }

  // "missing; the file has K1, K2, ...; FLAG picks another key".
  std::string MissingMessage(const std::string& flag, const std::string& first = "missing") const {
    std::string have;
    for (const std::string& name : storage_.root().keys()) have += (have.empty() ? "" : ", ") + name;
    return first + "; the file has " + (have.empty() ? "no entries" : have) + "; " + flag + " picks another key";
  }

  Entry Read(const std::string& key, const std::string& flag) const {
    const cv::FileNode node = storage_[key];
    if (node.empty() || node.isNone()) Fail(key, MissingMessage(flag));
    Entry entry;
    try {
      if (node.isMap()) {
        cv::Mat m;
        node >> m;
        if (m.empty()) Fail(key, "not a matrix (expected an opencv-matrix entry)");
        cv::Mat flat = m.reshape(1);  // channels become columns
        cv::Mat doubles;
        flat.convertTo(doubles, CV_64F);
        entry.rows = doubles.rows;
        entry.cols = doubles.cols;
        for (int r = 0; r < doubles.rows; ++r) {
          for (int c = 0; c < doubles.cols; ++c) entry.values.push_back(doubles.at<double>(r, c));
        }
      } else if (node.isSeq()) {
        // A plain list of numbers, or a list of rows.
        for (const cv::FileNode& item : node) {
          if (item.isSeq()) {
            for (const cv::FileNode& value : item) entry.values.push_back(Number(value, key));
            ++entry.rows;
          } else {
            entry.values.push_back(Number(item, key));
          }
        }
        if (entry.rows == 0) entry.rows = 1;
        entry.cols = int(entry.values.size()) / entry.rows;
        if (std::size_t(entry.rows * entry.cols) != entry.values.size()) Fail(key, "rows of different lengths");
      } else {
        Fail(key, "not a matrix");
      }
    } catch (const cv::Exception& e) {
      Fail(key, "cannot read the matrix: " + Oneline(e.msg));
    }
    for (double v : entry.values) {
      if (!std::isfinite(v)) Fail(key, "holds a value that is not finite");
    }
    return entry;
  }

  [[noreturn]] void Fail(const std::string& key, const std::string& message) const {
    throw InputError::At(path_, key, message);
  }

 private:
  static std::string Oneline(std::string text) {
    for (char& c : text) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    return text;
  }
  double Number(const cv::FileNode& node, const std::string& key) const {
    if (!node.isReal() && !node.isInt()) Fail(key, "holds something that is not a number");
    return double(node);
  }

  std::string path_;
  cv::FileStorage storage_;
};

Eigen::Matrix3d ReadIntrinsics(const OpenCvCalibrationFile& file, const std::string& key, const std::string& flag, CameraModel* model) {
  const Entry e = file.Read(key, flag);
  if (e.rows != 3 || e.cols != 3) file.Fail(key, "expected a 3 x 3 matrix, got " + e.Shape());
  Eigen::Matrix3d k;
  for (int i = 0; i < 9; ++i) k(i / 3, i % 3) = e.values[std::size_t(i)];
  std::string why;
  if (!model->SetK(k, &why)) file.Fail(key, why);
  if (!(model->fx > 0 && model->fy > 0)) file.Fail(key, "focal lengths K[0][0] and K[1][1] must be positive");
  return k;
}

int ReadDistortion(const OpenCvCalibrationFile& file, const std::string& key, const std::string& flag, CameraModel* model) {
  const Entry e = file.Read(key, flag);
  if (e.rows != 1 && e.cols != 1) file.Fail(key, "expected a vector of coefficients, got a " + e.Shape() + " matrix");
  const int n = int(e.values.size());
  if (n == 8 || n == 12 || n == 14) {
    // OpenCV's k1 k2 p1 p2 k3 k4 k5 k6 [s1 s2 s3 s4 [tau_x tau_y]]: the same
    // lens as Brown-Conrady only when every extra term is zero.
    static const char* extra_names[] = {"k4", "k5", "k6", "s1", "s2", "s3", "s4", "tau_x", "tau_y"};
    for (int i = 5; i < n; ++i) {
      if (e.values[std::size_t(i)] != 0) {
        const char* model_name = n == 8 ? "rational" : n == 12 ? "rational + thin-prism" : "rational + thin-prism + tilted";
        file.Fail(key, fmt::format("{} coefficients: OpenCV's {} lens model ({} = {:g}); the bundle's lens model "
                                   "is Brown-Conrady k1 k2 p1 p2 k3 only: calibrate without CALIB_RATIONAL_MODEL, "
                                   "CALIB_THIN_PRISM_MODEL and CALIB_TILTED_MODEL",
                                   n, model_name, extra_names[i - 5], e.values[std::size_t(i)]));
      }
    }
  } else if (n != 4 && n != 5) {
    file.Fail(key, "expected 4 or 5 distortion coefficients (k1 k2 p1 p2 [k3]), got " + std::to_string(n));
  }
  model->distortion = {0, 0, 0, 0, 0};
  for (int i = 0; i < std::min(n, 5); ++i) model->distortion[std::size_t(i)] = e.values[std::size_t(i)];
  return n;
}

Eigen::Matrix3d ReadRotation(const OpenCvCalibrationFile& file, const std::string& key, const std::string& flag) {
  const Entry e = file.Read(key, flag);
  if (e.values.size() == 3 && (e.rows == 1 || e.cols == 1)) {
    // Rodrigues vector: axis times angle.
    const Eigen::Vector3d w(e.values[0], e.values[1], e.values[2]);
    const double angle = w.norm();
    if (angle == 0) return Eigen::Matrix3d::Identity();
    return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  }
  if (e.rows != 3 || e.cols != 3) file.Fail(key, "expected a 3 x 3 rotation or a Rodrigues 3-vector, got " + e.Shape());
  Eigen::Matrix3d r;
  for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = e.values[std::size_t(i)];
  // Files round their numbers: accept a matrix within 1e-4 of a rotation and
  // store the nearest rotation (the bundle's tolerance is 1e-6).
  const double error = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(error <= 1e-4) || r.determinant() <= 0) {
    file.Fail(key, fmt::format("not a rotation (|R^T R - I| = {:.2g}, det R = {:.6g})", error, r.determinant()));
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

}  // namespace

ProcamCalibration LoadProcamCalibration(const std::string& path, const ProcamCalibrationOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InputError::At(path, "", why);
  const OpenCvCalibrationFile file(path);
  const CalibrationKeys& keys = options.keys;
  ProcamCalibration c;
  ReadIntrinsics(file, keys.camera_matrix, "--cam-int-key", &c.camera);
  c.camera_distortion_entries = ReadDistortion(file, keys.camera_distortion, "--cam-dist-key", &c.camera);
  ReadIntrinsics(file, keys.projector_matrix, "--proj-int-key", &c.projector);
  c.projector_distortion_entries = ReadDistortion(file, keys.projector_distortion, "--proj-dist-key", &c.projector);

  c.rotation_key = keys.rotation;
  if (keys.rotation == CalibrationKeys().rotation && !file.Has(keys.rotation) && file.Has("roration")) {
    c.rotation_key = "roration";  // kamino410/procam-calibration's spelling
  }
  if (!file.Has(c.rotation_key)) {
    file.Fail(c.rotation_key, file.MissingMessage("--rotation-key", keys.rotation == CalibrationKeys().rotation
                                                                        ? "missing (nor its misspelling roration)"
                                                                        : "missing"));
  }
  const Eigen::Matrix3d r = ReadRotation(file, c.rotation_key, "--rotation-key");

  const Entry t = file.Read(keys.translation, "--translation-key");
  if (t.values.size() != 3 || (t.rows != 1 && t.cols != 1)) {
    file.Fail(keys.translation, "expected 3 entries, got a " + t.Shape() + " matrix");
  }
  const double to_mm = options.translation_unit == "m" ? 1000.0 : options.translation_unit == "cm" ? 10.0 : 1.0;
  const Eigen::Vector3d translation_mm = to_mm * Eigen::Vector3d(t.values[0], t.values[1], t.values[2]);
  const Rigid3d given(r, translation_mm);
  c.camera_from_projector = options.rt_direction == "camera-to-projector" ? given.Inverse() : given;
  return c;
}

}  // namespace polescan
