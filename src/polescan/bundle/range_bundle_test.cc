#include "polescan/bundle/range_bundle.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <random>
#include <thread>
#include <utility>

#include <gtest/gtest.h>

#include "polescan/bundle/internal/chunk_filters.h"
#include "polescan/bundle/fixtures.h"
#include "polescan/bundle/internal/h5.h"
#include "polescan/bundle/range_sample.h"
#include "polescan/bundle/internal/shared_layout.h"
#include "polescan/bundle/test_card.h"
#include "polescan/util/error.h"
#include "polescan/util/expect_fields.h"
#include "polescan/util/sha256.h"
#include "tests/support/testing.h"
#include "tests/support/tiny_capture.h"

namespace polescan {
namespace {

using testing::ErrorOf;

namespace fs = std::filesystem;
const std::string kRigs = std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/";

fs::path FreshDir(const std::string& name) { return testing::FreshDir("range_bundle", name); }

CaptureMetadata TinyCapture() { return testing::TinyCaptureMetadata("range_bundle_test"); }

// tiny2 with its second rangefinder coding both axes (v first, then u), a
// 12-bit camera and a grey texture: the layout's other branches.
CaptureMetadata MixedCapture() {
  CaptureMetadata m = TinyCapture();
  RangefinderCapture& b = m.rangefinders[1];
  b.projector.coded_axes = CodedAxes::kUV;
  b.sequence.axes = {AxisCoding{PatternAxis::kV, 6, 1.0, 0.0}, AxisCoding{PatternAxis::kU, 6, 1.0, 0.0}};
  b.bit_depth = 12;
  b.texture_channels = 1;
  return m;
}

// Bitwise equality, so that NaN equals NaN.
template <typename T>
bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Opens a written bundle for editing, to make files a writer never would.
class RangeFileEditor {
 public:
  explicit RangeFileEditor(const std::string& path) {
    h5::SilenceErrorPrinting();
    file_ = h5::Id(h5::CheckId(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "open " + path));
  }
  ~RangeFileEditor() {
    if (file_.valid()) H5Fclose(file_.Release());
  }
  void SetString(const std::string& object, const std::string& name, const std::string& value) const {
    h5::Id o(h5::CheckId(H5Oopen(file_.get(), object.c_str(), H5P_DEFAULT), "open " + object));
    h5::WriteStringAttribute(o.get(), name, value);
  }
  void Delete(const std::string& path) const {
    h5::Check(H5Ldelete(file_.get(), path.c_str(), H5P_DEFAULT), "delete " + path);
  }
  // Replaces a dataset by a contiguous float64 one of the same shape.
  void ReplaceWithFloat64(const std::string& path) const {
    std::vector<hsize_t> dims;
    {
      h5::Id d(h5::CheckId(H5Dopen2(file_.get(), path.c_str(), H5P_DEFAULT), "open " + path));
      dims = h5::DescribeDataset(d.get()).dims;
    }
    Delete(path);
    std::size_t n = 1;
    for (hsize_t d : dims) n *= std::size_t(d);
    const std::vector<double> zeros(n, 0.0);
    const std::size_t slash = path.rfind('/');
    h5::Id parent(h5::CheckId(H5Gopen2(file_.get(), path.substr(0, slash).c_str(), H5P_DEFAULT), "open parent"));
    h5::WriteFloat64Dataset(parent.get(), path.substr(slash + 1), dims, zeros.data());
  }
  void WriteMask(const std::string& path, const std::vector<std::uint8_t>& mask) const {
    h5::Id d(h5::CheckId(H5Dopen2(file_.get(), path.c_str(), H5P_DEFAULT), "open " + path));
    h5::Check(H5Dwrite(d.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, mask.data()), "write " + path);
  }
  hid_t file() const { return file_.get(); }

 private:
  h5::Id file_;
};

std::size_t FirstValid(const RangeImage& r) {
  for (std::size_t i = 0; i < r.mask.size(); ++i) {
    if (r.mask[i] == kRangeValid) return i;
  }
  return r.mask.size();
}

TEST(RangeBundle, HeaderCopiesTheCapture) {
  const CaptureMetadata capture = MixedCapture();
  const RangeBundle b = MakeRangeBundleHeader(capture, "captures/S001.h5", std::string(64, 'a'), "test 1.0", {});
  EXPECT_EQ(b.created_utc, "2026-12-14T10:00:00Z");
  EXPECT_EQ(b.subject_id, "S001");
  EXPECT_EQ(b.rig_id, "tiny2");
  EXPECT_EQ(b.source_capture, "captures/S001.h5");
  ASSERT_EQ(b.rangefinders.size(), 2u);
  const RangeImage& r = b.rangefinders[1];
  EXPECT_EQ(r.id, "B1");
  EXPECT_EQ(r.time_slot, 1);
  EXPECT_EQ(r.width, 48);
  EXPECT_EQ(r.height, 36);
  EXPECT_EQ(r.coded_axes, (std::vector<PatternAxis>{PatternAxis::kV, PatternAxis::kU}));
  EXPECT_EQ(r.bit_depth, 12);
  EXPECT_EQ(r.camera.K(), capture.rangefinders[1].camera.K());
  EXPECT_EQ(r.nominal_world_from_camera.ToMatrix(), capture.rangefinders[1].nominal_world_from_camera.ToMatrix());
  ASSERT_EQ(r.projector_px.size(), 2u);
  EXPECT_EQ(r.projector_px[1].size(), 48u * 36u);
  EXPECT_TRUE(std::isnan(r.xyz_mm[0]));
  EXPECT_EQ(r.mask[0], 0);
  EXPECT_EQ(r.texture.data.size(), 48u * 36u);
  EXPECT_EQ(b.FindRangefinder("B1"), 1);
  EXPECT_EQ(b.FindRangefinder("Z9"), -1);
}

TEST(RangeBundle, SampleHasEveryReason) {
  const RangeBundle b = MakeSampleRangeBundle(MixedCapture());
  for (const RangeImage& r : b.rangefinders) {
    EXPECT_GT(r.counts.valid, 200) << r.id;
    EXPECT_GT(r.counts.low_contrast, 0) << r.id;
    EXPECT_GT(r.counts.saturated, 0) << r.id;
    EXPECT_GT(r.counts.impossible_code, 0) << r.id;
    EXPECT_GT(r.counts.unreliable_bit, 0) << r.id;
    EXPECT_GT(r.counts.inconsistent, 0) << r.id;
    EXPECT_GT(r.counts.interfered, 0) << r.id;
  }
}

TEST(RangeBundle, RoundTripIsExactNaNsIncluded) {
  const fs::path dir = FreshDir("round_trip");
  const std::string path = (dir / "range.h5").string();
  const RangeBundle written = MakeSampleRangeBundle(MixedCapture());
  WriteRangeBundle(path, written);
  EXPECT_TRUE(ValidateRangeBundle(path).empty());

  const RangeBundle read = ReadRangeBundle(path);
  EXPECT_EQ(read.format_version, kRangeFormatVersion);
  POLESCAN_EXPECT_FIELDS_EQ(read, written, created_utc, writer, subject_id, session_id, rig_id, kind, source_capture,
                            source_capture_sha256, provenance.ToJson());
  ASSERT_EQ(read.rangefinders.size(), written.rangefinders.size());
  for (std::size_t k = 0; k < written.rangefinders.size(); ++k) {
    const RangeImage& a = written.rangefinders[k];
    const RangeImage& b = read.rangefinders[k];
    POLESCAN_EXPECT_FIELDS_EQ(a, b, id, pole, time_slot, width, height, camera.K(), camera.distortion, projector.kind,
                              projector.coded_axes, projector.lens.K(), projector.lens.width,
                              camera_from_projector.ToMatrix(), nominal_world_from_camera.ToMatrix(), coded_axes,
                              bit_depth, texture_channels);
    EXPECT_TRUE(SameBits(a.xyz_mm, b.xyz_mm)) << a.id;
    ASSERT_EQ(a.projector_px.size(), b.projector_px.size());
    for (std::size_t axis = 0; axis < a.projector_px.size(); ++axis) {
      EXPECT_TRUE(SameBits(a.projector_px[axis], b.projector_px[axis])) << a.id << " axis " << axis;
    }
    EXPECT_TRUE(SameBits(a.contrast, b.contrast)) << a.id;
    EXPECT_TRUE(SameBits(a.residual_px, b.residual_px)) << a.id;
    EXPECT_EQ(a.mask, b.mask) << a.id;
    EXPECT_EQ(a.texture.channels, b.texture.channels);
    EXPECT_EQ(a.texture.data, b.texture.data) << a.id;
    EXPECT_TRUE(a.counts == b.counts) << a.id;
  }
  // The two axes of B1 hold different coordinates (v first, as coded).
  const RangeImage& b1 = read.rangefinders[1];
  const std::size_t i = FirstValid(b1);
  ASSERT_LT(i, b1.mask.size());
  EXPECT_NE(b1.projector_px[0][i], b1.projector_px[1][i]);
  EXPECT_GT(*std::max_element(b1.texture.data.begin(), b1.texture.data.end()), 255);  // 12-bit texture kept

  // Header only: counts without pixels.
  const RangeBundle header = ReadRangeBundle(path, RangeReadOptions{false});
  EXPECT_TRUE(header.rangefinders[0].counts == written.rangefinders[0].counts);
  EXPECT_TRUE(header.rangefinders[0].xyz_mm.empty());
}

TEST(RangeBundle, SameInputsGiveIdenticalBytes) {
  const fs::path dir = FreshDir("identical");
  const RangeBundle bundle = MakeSampleRangeBundle(MixedCapture());
  WriteRangeBundle((dir / "a.h5").string(), bundle);
  // A second apart: nothing in the file may depend on the clock.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  WriteRangeBundle((dir / "b.h5").string(), MakeSampleRangeBundle(MixedCapture()));
  EXPECT_EQ(Sha256OfFile((dir / "a.h5").string()), Sha256OfFile((dir / "b.h5").string()));
}

TEST(RangeBundle, WriterRefusesInconsistentBundlesAndLeavesNothing) {
  const fs::path dir = FreshDir("refuse");
  const std::string path = (dir / "range.h5").string();
  const RangeBundle good = MakeSampleRangeBundle(TinyCapture());

  RangeBundle bad = good;
  RangeImage& a1 = bad.rangefinders[0];
  const std::size_t background = 0;  // the top-left corner is background
  ASSERT_EQ(a1.mask[background] & kRangeValid, 0);
  a1.xyz_mm[3 * background + 2] = 900.0f;
  EXPECT_EQ(ErrorOf([&] { WriteRangeBundle(path, bad); }),
            path + ": /rangefinders/A1/xyz_mm: 1 pixel not NaN where the mask says invalid (bit 1 clear), first at "
                   "row 0, column 0");
  try {
    WriteRangeBundle(path, bad);
  } catch (const InternalError&) {
  } catch (...) {
    ADD_FAILURE() << "an inconsistent bundle is the caller's bug: InternalError";
  }

  bad = good;
  bad.rangefinders[1].mask[5] = kRangeValid | kRangeSaturated;
  EXPECT_NE(ErrorOf([&] { WriteRangeBundle(path, bad); })
                .find("/rangefinders/B1/mask: 1 pixel combining bit 1 (valid) with another bit, first at row 0, column 5"),
            std::string::npos);

  bad = good;
  bad.rangefinders[0].mask[0] = kRangeInterfered;  // a reason changed after the counts were taken
  EXPECT_NE(ErrorOf([&] { WriteRangeBundle(path, bad); }).find("/rangefinders/A1: low_contrast_pixels "),
            std::string::npos)
      << ErrorOf([&] { WriteRangeBundle(path, bad); });

  bad = good;
  bad.rangefinders[0].mask[7] = 0;
  bad.rangefinders[0].UpdateCounts();
  EXPECT_NE(ErrorOf([&] { WriteRangeBundle(path, bad); }).find("/rangefinders/A1/mask: 1 pixel with mask 0"),
            std::string::npos);

  bad = good;
  bad.rangefinders[1].contrast.pop_back();
  EXPECT_NE(ErrorOf([&] { WriteRangeBundle(path, bad); }).find("/rangefinders/B1/contrast: holds the wrong number"),
            std::string::npos);

  bad = good;
  bad.source_capture_sha256 = "abc";
  EXPECT_NE(ErrorOf([&] { WriteRangeBundle(path, bad); }).find(": /: source_capture_sha256 \"abc\""), std::string::npos);

  bad = good;
  bad.rangefinders[0].coded_axes = {PatternAxis::kU};
  EXPECT_NE(ErrorOf([&] { WriteRangeBundle(path, bad); })
                .find("/rangefinders/A1: coded_axes [\"u\"] are not the projector's coded_axes \"v\""),
            std::string::npos);

  EXPECT_NE(ErrorOf([&] { WriteRangeBundle(path, good, RangeWriterOptions{12, 64}); }).find("deflate_level"),
            std::string::npos);
  EXPECT_TRUE(fs::is_empty(dir));
}

class BrokenFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = FreshDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    bundle_ = MakeSampleRangeBundle(TinyCapture());
    path_ = (dir_ / "range.h5").string();
    WriteRangeBundle(path_, bundle_);
  }
  // The reader's message, which must also be among the validator's.
  std::string ReadError() const {
    const std::string message = ErrorOf([&] { ReadRangeBundle(path_); });
    bool listed = false;
    for (const Violation& v : ValidateRangeBundle(path_)) listed = listed || message == path_ + ": " + v.ToString();
    EXPECT_TRUE(listed) << message;
    return message;
  }
  fs::path dir_;
  RangeBundle bundle_;
  std::string path_;
};

TEST_F(BrokenFiles, Truncated) {
  fs::resize_file(path_, fs::file_size(path_) / 2);
  EXPECT_EQ(ReadError().rfind(path_ + ": /: not a readable HDF5 file", 0), 0u) << ReadError();
}

TEST_F(BrokenFiles, NotAFile) {
  EXPECT_EQ(ErrorOf([&] { ReadRangeBundle((dir_ / "none.h5").string()); }),
            (dir_ / "none.h5").string() + ": /: file does not exist");
}

TEST_F(BrokenFiles, WrongDtype) {
  RangeFileEditor(path_).ReplaceWithFloat64("/rangefinders/A1/contrast");
  EXPECT_EQ(ReadError(), path_ + ": /rangefinders/A1/contrast: dtype float64, expected float32");
}

TEST_F(BrokenFiles, MissingDataset) {
  RangeFileEditor(path_).Delete("/rangefinders/B1/mask");
  EXPECT_EQ(ReadError(), path_ + ": /rangefinders/B1/mask: required dataset is missing");
}

TEST_F(BrokenFiles, FlippedByteInAChunk) {
  // The pixels' filters are undone outside HDF5 (layout::ReadRowChunks): a
  // stored chunk whose checksum fails is still named, by its rows.
  FlipByteInChunk(path_, "/rangefinders/A1/xyz_mm", 0);
  EXPECT_EQ(ReadError().rfind(path_ + ": /rangefinders/A1/xyz_mm: rows from 0: data cannot be read (Fletcher32 checksum "
                              "mismatch)", 0), 0u) << ReadError();
}

TEST_F(BrokenFiles, MaskDisagreesWithXyz) {
  std::vector<std::uint8_t> mask = bundle_.rangefinders[0].mask;
  const std::size_t i = FirstValid(bundle_.rangefinders[0]);
  ASSERT_LT(i, mask.size());
  mask[i] = kRangeLowContrast;
  RangeFileEditor(path_).WriteMask("/rangefinders/A1/mask", mask);
  const int w = bundle_.rangefinders[0].width;
  EXPECT_EQ(ReadError(), path_ + ": /rangefinders/A1/xyz_mm: 1 pixel not NaN where the mask says invalid (bit 1 "
                                 "clear), first at row " + std::to_string(i / w) + ", column " + std::to_string(i % w));
  // The validator also sees the stale counts and projector coordinates.
  const std::vector<Violation> all = ValidateRangeBundle(path_);
  EXPECT_GE(all.size(), 3u);
}

TEST_F(BrokenFiles, MajorVersionTwo) {
  RangeFileEditor(path_).SetString("/", "format_version", "2.0.0");
  EXPECT_EQ(ReadError(), path_ + ": /: format_version \"2.0.0\": unsupported major version 2 (this reader knows 1)");
}

TEST_F(BrokenFiles, CaptureIsNotARangeBundle) {
  const std::string capture = (dir_ / "capture.h5").string();
  WriteTestCardBundle(capture, TinyCapture());
  EXPECT_EQ(ErrorOf([&] { ReadRangeBundle(capture); }),
            capture + ": /: format_name \"polescan-capture\", expected \"polescan-range\"");
  EXPECT_EQ(ReadFormatName(capture), "polescan-capture");
  EXPECT_EQ(ReadFormatName(path_), "polescan-range");
  EXPECT_EQ(ReadFormatName((dir_ / "none.h5").string()), "");
}

TEST_F(BrokenFiles, FutureMinorVersionWithExtrasIsRead) {
  {
    RangeFileEditor e(path_);
    e.SetString("/", "format_version", "1.4.2");
    e.SetString("/rangefinders/A1", "future_note", "from a later writer");
    const double values[2] = {1, 2};
    h5::Id g(H5Gopen2(e.file(), "/rangefinders/A1", H5P_DEFAULT));
    h5::WriteFloat64Dataset(g.get(), "future_dataset", {2}, values);
  }
  EXPECT_TRUE(ValidateRangeBundle(path_).empty());
  const RangeBundle b = ReadRangeBundle(path_);
  EXPECT_EQ(b.format_version, "1.4.2");
  EXPECT_EQ(b.rangefinders[0].mask, bundle_.rangefinders[0].mask);
}

TEST_F(BrokenFiles, ValidatorListsEveryViolation) {
  {
    RangeFileEditor e(path_);
    e.SetString("/", "kind", "person");
    e.Delete("/rangefinders/A1/texture");
    e.ReplaceWithFloat64("/rangefinders/B1/xyz_mm");
  }
  const std::vector<Violation> violations = ValidateRangeBundle(path_);
  std::set<std::string> paths;
  for (const Violation& v : violations) paths.insert(v.path);
  EXPECT_TRUE(paths.count("/")) << violations.size();
  EXPECT_TRUE(paths.count("/rangefinders/A1/texture"));
  EXPECT_TRUE(paths.count("/rangefinders/B1/xyz_mm"));
}

TEST(RangeBundle, ChunksFilteredOutsideHdf5AreTheBytesHdf5Stores) {
  // The writer filters chunks on every core (layout::FilterChunk) and hands
  // HDF5 the stored bytes: they must be the bytes H5Dwrite stores itself,
  // padded last chunk included, and the reader's UnfilterChunk must undo
  // them. Float rows with shuffle, bytes without, deflate on and off.
  const fs::path dir = FreshDir("chunk_filters");
  const std::string path = (dir / "chunks.h5").string();
  h5::Id file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  ASSERT_TRUE(file.valid());
  std::mt19937 random(5);
  struct Case {
    hid_t file_type, memory_type;
    std::size_t element;
    bool shuffle;
    int level;
  };
  const std::vector<Case> cases = {{H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, 4, true, 1},
                                   {H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, 4, true, 0},
                                   {H5T_STD_U8LE, H5T_NATIVE_UINT8, 1, false, 1},
                                   {H5T_STD_U16LE, H5T_NATIVE_UINT16, 2, true, 6}};
  const std::vector<hsize_t> dims = {70, 33, 3}, chunk = {64, 33, 3};  // a partial last chunk of 6 rows
  const std::size_t row_bytes = 33 * 3, chunk_values = 64 * row_bytes;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    // Smooth values with noise, so that deflate has something to find.
    std::vector<std::uint8_t> data(70 * row_bytes * c.element);
    for (std::size_t i = 0; i < data.size(); ++i) data[i] = std::uint8_t((i / 7) % 13 + random() % 3);
    const std::string name = "case" + std::to_string(k);
    h5::Id by_hdf5 = layout::CreateChunkedDataset(file.get(), name + "_hdf5", c.file_type, dims, chunk, c.shuffle, c.level);
    ASSERT_GE(H5Dwrite(by_hdf5.get(), c.memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), 0);
    h5::Id by_us = layout::CreateChunkedDataset(file.get(), name + "_ours", c.file_type, dims, chunk, c.shuffle, c.level);
    for (hsize_t first = 0; first < 70; first += 64) {
      std::vector<std::uint8_t> padded(chunk_values * c.element, 0);
      const std::size_t rows = std::min<std::size_t>(64, 70 - first);
      std::memcpy(padded.data(), data.data() + first * row_bytes * c.element, rows * row_bytes * c.element);
      const std::vector<std::uint8_t> stored = layout::FilterChunk(padded.data(), padded.size(), c.element, c.shuffle, c.level);
      const hsize_t offset[3] = {first, 0, 0};
      ASSERT_GE(H5Dwrite_chunk(by_us.get(), H5P_DEFAULT, 0, offset, stored.size(), stored.data()), 0);
      hsize_t size = 0;
      ASSERT_GE(H5Dget_chunk_storage_size(by_hdf5.get(), offset, &size), 0);
      std::vector<std::uint8_t> theirs(size);
      std::uint32_t skipped = 1;
      ASSERT_GE(H5Dread_chunk(by_hdf5.get(), H5P_DEFAULT, offset, &skipped, theirs.data()), 0);
      EXPECT_EQ(skipped, 0u);
      EXPECT_EQ(stored, theirs) << name << ", chunk at row " << first;
      // And back.
      h5::Id dcpl(H5Dget_create_plist(by_hdf5.get()));
      const layout::ChunkFilters filters = layout::ChunkFiltersOf(dcpl.get());
      ASSERT_TRUE(filters.known);
      std::vector<std::uint8_t> back(padded.size()), scratch;
      std::string problem;
      ASSERT_TRUE(layout::UnfilterChunk(theirs, filters, c.element, back.data(), back.size(), &scratch, &problem)) << problem;
      EXPECT_EQ(back, padded) << name;
      // HDF5 also reads the sum as releases up to 1.6.2 stored it on
      // little-endian machines, the bytes of each 16-bit half swapped.
      std::vector<std::uint8_t> legacy = theirs;
      std::swap(legacy[legacy.size() - 4], legacy[legacy.size() - 3]);
      std::swap(legacy[legacy.size() - 2], legacy[legacy.size() - 1]);
      EXPECT_TRUE(layout::UnfilterChunk(legacy, filters, c.element, back.data(), back.size(), &scratch, &problem));
      EXPECT_EQ(back, padded) << name << ", legacy checksum";
      theirs[theirs.size() / 2] ^= 1;  // one flipped bit: the checksum finds it
      EXPECT_FALSE(layout::UnfilterChunk(theirs, filters, c.element, back.data(), back.size(), &scratch, &problem));
      EXPECT_EQ(problem, "Fletcher32 checksum mismatch");
    }
    // HDF5 reads what we stored as it reads its own.
    std::vector<std::uint8_t> read(data.size());
    ASSERT_GE(H5Dread(by_us.get(), c.memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, read.data()), 0);
    EXPECT_EQ(read, data) << name;
  }
}

}  // namespace
}  // namespace polescan
