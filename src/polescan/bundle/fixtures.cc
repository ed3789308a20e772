#include "polescan/bundle/fixtures.h"

#include <filesystem>
#include <fstream>
#include <functional>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/bundle/internal/h5.h"
#include "polescan/bundle/internal/metadata_check.h"
#include "polescan/bundle/test_card.h"
#include "polescan/rig/rig.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;

// Fixed header and provenance: fixtures must be byte-reproducible.
CaptureMetadata FixtureMetadata(const Rig& rig) {
  CaptureHeader header;
  header.created_utc = "2026-01-01T00:00:00Z";
  header.writer = "polescan-make-fixtures (format fixtures v1)";
  header.subject_id = "test-card";
  header.session_id = "fixtures";
  Provenance provenance;
  provenance.tool = "polescan-make-fixtures";
  provenance.version = kCaptureFormatVersion;
  provenance.git_revision = "fixture";
  provenance.options = {{"scene", "flat test card at 1000 mm"}};
  return MakeCaptureMetadata(rig, header, provenance, 3);
}

// Opens a just-written fixture for editing.
class FixtureEditor {
 public:
  explicit FixtureEditor(const std::string& path) {
    h5::SilenceErrorPrinting();
    file_ = h5::Id(h5::CheckId(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "open fixture " + path));
  }
  ~FixtureEditor() {
    if (file_.valid()) H5Fclose(file_.Release());
  }
  hid_t file() const { return file_.get(); }
  h5::Id Open(const std::string& path) const {
    return h5::Id(h5::CheckId(H5Oopen(file_.get(), path.c_str(), H5P_DEFAULT), "open " + path));
  }
  void SetString(const std::string& object, const std::string& name, const std::string& value) const {
    h5::Id o = Open(object);
    h5::WriteStringAttribute(o.get(), name, value);
  }
  void SetInt(const std::string& object, const std::string& name, int value) const {
    h5::Id o = Open(object);
    h5::WriteInt32Attribute(o.get(), name, value);
  }
  void DeleteAttribute(const std::string& object, const std::string& name) const {
    h5::Id o = Open(object);
    h5::Check(H5Adelete(o.get(), name.c_str()), "delete attribute " + name);
  }
  void Delete(const std::string& path) const { h5::Check(H5Ldelete(file_.get(), path.c_str(), H5P_DEFAULT), "delete " + path); }
  // Replaces a dataset by a new one of the given type and shape, filled with `fill` bytes.
  void Replace(const std::string& path, hid_t type, const std::vector<hsize_t>& dims, hid_t dcpl) const {
    Delete(path);
    h5::Id space(H5Screate_simple(int(dims.size()), dims.data(), nullptr));
    h5::Id d(h5::CheckId(H5Dcreate2(file_.get(), path.c_str(), type, space.get(), H5P_DEFAULT, dcpl, H5P_DEFAULT),
                         "create " + path));
  }
  void ReplaceFrames(const std::string& path, hid_t type, const std::vector<hsize_t>& dims,
                     const std::function<void(hid_t)>& add_filters, bool write_data = true) const {
    h5::Id dcpl = h5::DatasetCreationProperties();
    std::vector<hsize_t> chunk = dims;
    chunk[0] = 1;
    h5::Check(H5Pset_chunk(dcpl.get(), int(chunk.size()), chunk.data()), "chunk");
    add_filters(dcpl.get());
    Replace(path, type, dims, dcpl.get());
    if (write_data) {
      h5::Id d(H5Dopen2(file_.get(), path.c_str(), H5P_DEFAULT));
      hsize_t n = 1;
      for (hsize_t x : dims) n *= x;
      std::vector<std::uint16_t> data(n);
      for (hsize_t i = 0; i < n; ++i) data[i] = std::uint16_t((i * 37) % 200);
      h5::Check(H5Dwrite(d.get(), H5T_NATIVE_UINT16, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "write " + path);
    }
  }
  void WriteMatrix(const std::string& parent, const std::string& name, const std::vector<hsize_t>& dims,
                   const std::vector<double>& values) const {
    Delete(parent + "/" + name);
    h5::Id p = Open(parent);
    h5::WriteFloat64Dataset(p.get(), name, dims, values.data());
  }

 private:
  h5::Id file_;
};

}  // namespace

void FlipByteInChunk(const std::string& path, const std::string& dataset_path, int chunk_index) {
  haddr_t address = 0;
  hsize_t size = 0;
  {
    h5::SilenceErrorPrinting();
    h5::Id file(h5::CheckId(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open " + path));
    h5::Id dataset(h5::CheckId(H5Dopen2(file.get(), dataset_path.c_str(), H5P_DEFAULT), "open " + dataset_path));
    h5::Id space(H5Dget_space(dataset.get()));
    hsize_t offset[3];
    unsigned mask = 0;
    h5::Check(H5Dget_chunk_info(dataset.get(), space.get(), hsize_t(chunk_index), offset, &mask, &address, &size),
              "chunk info");
  }
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(std::streamoff(address + size / 2));
  char byte = 0;
  f.read(&byte, 1);
  byte = char(byte ^ 0x5a);
  f.seekp(std::streamoff(address + size / 2));
  f.write(&byte, 1);
}

namespace {

// folder/name with any earlier file of that name removed.
std::string FreshFixturePath(const std::string& folder, const std::string& name) {
  const fs::path p = fs::path(folder) / name;
  fs::remove(p);
  return p.string();
}

// The valid fixtures: both sample types, both projector axes, a later minor version.
void WriteValidFixtures(const CaptureMetadata& base, const std::string& folder, std::vector<FixtureRecord>* out) {
  std::vector<FixtureRecord>& records = *out;
  auto target = [&](const std::string& name) { return FreshFixturePath(folder, name); };
  {
    const std::string name = "valid/tiny2-uint8.h5";
    WriteTestCardBundle(target(name), base);
    records.push_back({name, true, "", "", "two rangefinders, 8-bit, 6-bit Gray code with inverses, white and black first"});
  }
  {
    const std::string name = "valid/tiny2-uint16-opencv-uv.h5";
    CaptureMetadata m = base;
    for (RangefinderCapture& rf : m.rangefinders) {
      rf.bit_depth = 12;
      rf.projector.kind = ProjectorKind::kProjector;
      rf.projector.coded_axes = CodedAxes::kUV;
      rf.sequence = MakeOpenCvGrayCodeSequence(rf.projector.lens.width, rf.projector.lens.height);
      rf.texture_channels = 1;
      rf.timestamps_s.clear();
      rf.exposure_s.clear();
      for (int f = 0; f < rf.num_frames(); ++f) {
        rf.timestamps_s.push_back(0.01 + 0.02 * f + rf.time_slot * 0.02 * rf.num_frames());
        rf.exposure_s.push_back(0.01);
      }
    }
    WriteTestCardBundle(target(name), m);
    records.push_back({name, true, "", "", "12-bit samples in uint16, both projector axes in OpenCV GrayCodePattern order, grey texture"});
  }
  {
    const std::string name = "valid/future-minor-version.h5";
    const std::string path = target(name);
    WriteTestCardBundle(path, base);
    FixtureEditor e(path);
    e.SetString("/", "format_version", "1.4.0");
    e.SetString("/", "added_in_1_4", "readers of 1.x ignore what they do not know");
    h5::Id extra = h5::CreateGroup(e.file(), "calibration_hints");
    records.push_back({name, true, "", "", "a later minor version with an unknown attribute and group: readers of 1.x accept it"});
  }
}

// The invalid fixtures with one violation each, made by editing a valid file.
void WriteInvalidFixtures(const CaptureMetadata& base, const std::string& folder, std::vector<FixtureRecord>* out) {
  std::vector<FixtureRecord>& records = *out;
  auto target = [&](const std::string& name) { return FreshFixturePath(folder, name); };
  struct InvalidCase {
    std::string name, path, message, description;
    std::function<void(const FixtureEditor&)> edit;
  };
  const std::string a1 = "/rangefinders/A1", b1 = "/rangefinders/B1";
  const hsize_t frames = hsize_t(base.rangefinders[0].num_frames());
  const hsize_t h = hsize_t(base.rangefinders[0].camera.height), w = hsize_t(base.rangefinders[0].camera.width);
  auto checksum_only = [](hid_t dcpl) { H5Pset_fletcher32(dcpl); };
  const std::vector<InvalidCase> cases = {
      {"unknown-major-version", "/", "unsupported major version 2", "format_version 2.0.0",
       [](const FixtureEditor& e) { e.SetString("/", "format_version", "2.0.0"); }},
      {"wrong-format-name", "/", "format_name \"some-other-format\", expected \"polescan-capture\"",
       "another format's name", [](const FixtureEditor& e) { e.SetString("/", "format_name", "some-other-format"); }},
      {"missing-root-attribute", "/", "attribute session_id is missing", "no session_id",
       [](const FixtureEditor& e) { e.DeleteAttribute("/", "session_id"); }},
      {"bad-created-utc", "/", "created_utc \"yesterday\" is not ISO 8601 UTC", "created_utc not a time",
       [](const FixtureEditor& e) { e.SetString("/", "created_utc", "yesterday"); }},
      {"missing-frames", a1 + "/frames", "required dataset is missing", "no pattern stack",
       [&](const FixtureEditor& e) { e.Delete(a1 + "/frames"); }},
      {"missing-sequence-column", b1 + "/sequence/bit", "required dataset is missing", "sequence without bits",
       [&](const FixtureEditor& e) { e.Delete(b1 + "/sequence/bit"); }},
      {"missing-provenance", "/provenance", "required group is missing", "no provenance group",
       [](const FixtureEditor& e) { e.Delete("/provenance"); }},
      {"wrong-frames-dtype", a1 + "/frames", "dtype float32, expected uint8 or uint16", "float32 stack",
       [&](const FixtureEditor& e) { e.ReplaceFrames(a1 + "/frames", H5T_IEEE_F32LE, {frames, h, w}, checksum_only); }},
      {"wrong-frames-shape", a1 + "/frames", "does not match the camera's 48 x 36", "stack one column short",
       [&](const FixtureEditor& e) { e.ReplaceFrames(a1 + "/frames", H5T_STD_U8LE, {frames, h, w - 1}, checksum_only); }},
      {"frame-count-mismatch", a1 + "/frames", "13 frames, but the sequence describes 14", "stack one frame short",
       [&](const FixtureEditor& e) { e.ReplaceFrames(a1 + "/frames", H5T_STD_U8LE, {frames - 1, h, w}, checksum_only); }},
      {"too-many-frames", a1 + "/frames", "1025 frames, more than the limit of 1024", "stack beyond the frame limit",
       [&](const FixtureEditor& e) { e.ReplaceFrames(a1 + "/frames", H5T_STD_U8LE, {1025, h, w}, checksum_only, false); }},
      {"image-too-large", a1 + "/camera", "exceeds the limit of 16384", "camera width beyond the size limit",
       [&](const FixtureEditor& e) { e.SetInt(a1 + "/camera", "width", 16385); }},
      {"wrong-matrix-shape", a1 + "/camera/K", "shape [2, 3], expected [3, 3]", "K is 2 x 3",
       [&](const FixtureEditor& e) { e.WriteMatrix(a1 + "/camera", "K", {2, 3}, {60, 0, 23.5, 0, 60, 17.5}); }},
      {"unknown-sequence-role", a1 + "/sequence/role", "frame 3: unknown role \"grey_code\"", "misspelt role",
       [&](const FixtureEditor& e) {
         e.Delete(a1 + "/sequence/role");
         std::vector<std::string> roles;
         for (const FrameSpec& f : base.rangefinders[0].sequence.frames) roles.push_back(ToString(f.role));
         roles[3] = "grey_code";
         h5::Id g = e.Open(a1 + "/sequence");
         h5::WriteStringDataset(g.get(), "role", roles);
       }},
      {"undecodable-sequence", a1 + "/sequence", "appears more than once", "bit 5 listed twice, bit 4 never",
       [&](const FixtureEditor& e) {
         e.Delete(a1 + "/sequence/bit");
         std::vector<std::int32_t> bits;
         for (const FrameSpec& f : base.rangefinders[0].sequence.frames) bits.push_back(f.bit == 4 ? 5 : f.bit);
         h5::Id g = e.Open(a1 + "/sequence");
         h5::WriteInt32Dataset(g.get(), "bit", bits);
       }},
      {"non-monotonic-timestamps", a1 + "/timestamps_s", "frame 5: timestamps must be finite, >= 0 and non-decreasing",
       "time runs backwards",
       [&](const FixtureEditor& e) {
         std::vector<double> t = base.rangefinders[0].timestamps_s;
         std::swap(t[4], t[5]);
         e.WriteMatrix(a1, "timestamps_s", {frames}, t);
       }},
      {"bad-transform", b1 + "/nominal_world_from_camera", "not a rigid transform", "pose with a scaled rotation",
       [&](const FixtureEditor& e) {
         Eigen::Matrix4d m = base.rangefinders[1].nominal_world_from_camera.ToMatrix();
         m.topLeftCorner<3, 3>() *= 1.05;
         std::vector<double> v;
         for (int i = 0; i < 4; ++i) {
           for (int j = 0; j < 4; ++j) v.push_back(m(i, j));
         }
         e.WriteMatrix(b1, "nominal_world_from_camera", {4, 4}, v);
       }},
      {"time-slot-out-of-range", a1, "time_slot 5 outside 0..1", "slot beyond the rig's two",
       [&](const FixtureEditor& e) { e.SetInt(a1, "time_slot", 5); }},
      {"unknown-pole", a1, "pole \"Z\" is not in /rig/poles", "rangefinder on a pole the rig lacks",
       [&](const FixtureEditor& e) { e.SetString(a1, "pole", "Z"); }},
      {"unlisted-rangefinder", "/rangefinders/C1", "not listed in /rangefinders ids", "a rangefinder group not in ids",
       [&](const FixtureEditor& e) {
         h5::Id g = e.Open("/rangefinders");
         h5::CreateGroup(g.get(), "C1");
       }},
      {"texture-shape", a1 + "/texture", "expected [36, 48, 1 or 3]", "texture with 2 channels",
       [&](const FixtureEditor& e) {
         h5::Id dcpl = h5::DatasetCreationProperties();
         const hsize_t chunk[3] = {h, w, 2};
         H5Pset_chunk(dcpl.get(), 3, chunk);
         H5Pset_fletcher32(dcpl.get());
         e.Replace(a1 + "/texture", H5T_STD_U8LE, {h, w, 2}, dcpl.get());
       }},
      {"external-link", a1 + "/frames", "external link", "stack linked from another file",
       [&](const FixtureEditor& e) {
         e.Delete(a1 + "/frames");
         h5::Id g = e.Open(a1);
         h5::Check(H5Lcreate_external("elsewhere.h5", "/frames", g.get(), "frames", H5P_DEFAULT, H5P_DEFAULT), "link");
       }},
      {"external-storage", a1 + "/texture", "external storage", "texture bytes kept in a raw side file",
       [&](const FixtureEditor& e) {
         h5::Id dcpl = h5::DatasetCreationProperties();
         h5::Check(H5Pset_external(dcpl.get(), "texture.raw", 0, h * w * 3), "external");
         e.Replace(a1 + "/texture", H5T_STD_U8LE, {h, w, 3}, dcpl.get());
       }},
      {"disallowed-filter", a1 + "/frames", "filter 6 (", "stack with the scale-offset filter",
       [&](const FixtureEditor& e) {
         e.ReplaceFrames(a1 + "/frames", H5T_STD_U8LE, {frames, h, w}, [](hid_t dcpl) {
           H5Pset_scaleoffset(dcpl, H5Z_SO_INT, H5Z_SO_INT_MINBITS_DEFAULT);
           H5Pset_fletcher32(dcpl);
         });
       }},
      {"plugin-filter", a1 + "/frames", "filter 32004 (", "stack naming the LZ4 plugin filter",
       [&](const FixtureEditor& e) {
         e.ReplaceFrames(a1 + "/frames", H5T_STD_U8LE, {frames, h, w},
                         [](hid_t dcpl) {
                           h5::Check(H5Pset_filter(dcpl, 32004, H5Z_FLAG_OPTIONAL, 0, nullptr), "lz4 filter");
                           H5Pset_fletcher32(dcpl);
                         });
       }},
      {"no-checksum", a1 + "/frames", "no Fletcher32 checksum", "stack without checksums",
       [&](const FixtureEditor& e) {
         e.ReplaceFrames(a1 + "/frames", H5T_STD_U8LE, {frames, h, w}, [](hid_t dcpl) { H5Pset_deflate(dcpl, 1); });
       }},
  };
  for (const InvalidCase& c : cases) {
    const std::string name = "invalid/" + c.name + ".h5";
    const std::string path = target(name);
    WriteTestCardBundle(path, base);
    {
      FixtureEditor editor(path);
      c.edit(editor);
    }
    records.push_back({name, false, c.path, c.message, c.description});
  }
}

// Files damaged below HDF5's structure: a flipped byte, a truncation, not HDF5 at all.
void WriteDamagedFixtures(const CaptureMetadata& base, const std::string& folder, std::vector<FixtureRecord>* out) {
  std::vector<FixtureRecord>& records = *out;
  const std::string a1 = "/rangefinders/A1";
  auto target = [&](const std::string& name) { return FreshFixturePath(folder, name); };
  {
    const std::string name = "invalid/checksum-failure.h5";
    const std::string path = target(name);
    WriteTestCardBundle(path, base);
    FlipByteInChunk(path, a1 + "/frames", 3);
    records.push_back({name, false, a1 + "/frames", "frame 3: data cannot be read",
                       "one byte of frame 3 flipped on disk"});
  }
  {
    const std::string name = "invalid/truncated.h5";
    const std::string path = target(name);
    WriteTestCardBundle(path, base);
    fs::resize_file(path, fs::file_size(path) / 2);
    records.push_back({name, false, "/", "not a readable HDF5 file", "the second half of the file is missing"});
  }
  {
    const std::string name = "invalid/not-hdf5.h5";
    WriteFileAtomically(target(name), "polescan capture? no: this is a text file.\n");
    records.push_back({name, false, "/", "not a readable HDF5 file", "a text file with the .h5 extension"});
  }
}

}  // namespace

std::vector<FixtureRecord> WriteFormatFixtures(const std::string& rig_path, const std::string& folder) {
  const Rig rig = LoadRig(rig_path);
  fs::create_directories(fs::path(folder) / "valid");
  fs::create_directories(fs::path(folder) / "invalid");
  std::vector<FixtureRecord> records;
  const CaptureMetadata base = FixtureMetadata(rig);
  WriteValidFixtures(base, folder, &records);
  WriteInvalidFixtures(base, folder, &records);
  WriteDamagedFixtures(base, folder, &records);

  nlohmann::json manifest = nlohmann::json::array();
  for (const FixtureRecord& r : records) {
    nlohmann::json j = {{"file", r.file}, {"valid", r.valid}, {"description", r.description}};
    if (!r.valid) {
      j["expected_path"] = r.expected_path;
      j["expected_message"] = r.expected_message;
    }
    manifest.push_back(j);
  }
  WriteFileAtomically((fs::path(folder) / "fixtures.json").string(), manifest.dump(2) + "\n");
  return records;
}

}  // namespace polescan
