#include "polescan/bundle/truth_bundle.h"

#include <cmath>

#include "polescan/bundle/internal/h5.h"
#include "polescan/bundle/internal/shared_layout.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

constexpr const char* kTruthFormatName = "polescan-capture-truth";
constexpr const char* kTruthFormatVersion = "1.1.0";

void WriteImage(hid_t group, const std::string& name, hid_t file_type, hid_t memory_type, int width, int height,
                const void* data) {
  h5::Id dcpl = h5::DatasetCreationProperties();
  const hsize_t dims[2] = {hsize_t(height), hsize_t(width)};
  h5::Check(H5Pset_chunk(dcpl.get(), 2, dims), "chunk " + name);
  h5::Check(H5Pset_shuffle(dcpl.get()), "shuffle " + name);
  h5::Check(H5Pset_deflate(dcpl.get(), 1), "deflate " + name);
  h5::Check(H5Pset_fletcher32(dcpl.get()), "fletcher32 " + name);
  h5::Id space(H5Screate_simple(2, dims, nullptr));
  h5::Id dataset(h5::CheckId(H5Dcreate2(group, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                             "create " + name));
  h5::Check(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
}

template <typename T>
std::vector<T> ReadImage(const std::string& file, hid_t group, const std::string& path, const std::string& name,
                         hid_t memory_type, int width, int height) {
  h5::Id dataset(H5Dopen2(group, name.c_str(), H5P_DEFAULT));
  if (!dataset.valid()) throw InputError::At(file, path + "/" + name, "required dataset is missing");
  const h5::DatasetInfo info = h5::DescribeDataset(dataset.get());
  if (info.dims != std::vector<hsize_t>{hsize_t(height), hsize_t(width)}) {
    throw InputError::At(file, path + "/" + name, "shape does not match width x height");
  }
  std::vector<T> values(std::size_t(width) * std::size_t(height));
  if (H5Dread(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) {
    throw InputError::At(file, path + "/" + name, "cannot be read: " + h5::ErrorStackText());
  }
  return values;
}

Rigid3d ReadMatrix(const std::string& file, hid_t group, const std::string& path, const std::string& name) {
  h5::Id dataset(H5Dopen2(group, name.c_str(), H5P_DEFAULT));
  if (!dataset.valid()) throw InputError::At(file, path + "/" + name, "required dataset is missing");
  const std::vector<double> v = h5::ReadAllFloat64(dataset.get());
  if (v.size() != 16) throw InputError::At(file, path + "/" + name, "must be 4 x 4");
  Eigen::Matrix4d m;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) m(i, j) = v[std::size_t(4 * i + j)];
  }
  Rigid3d t;
  std::string why;
  if (!Rigid3d::FromMatrix(m, &t, &why)) throw InputError::At(file, path + "/" + name, "not a rigid transform: " + why);
  return t;
}

}  // namespace

void WriteRangeTruth(const std::string& path, const std::vector<RangefinderTruth>& truth, const Provenance& provenance) {
  h5::SilenceErrorPrinting();
  AtomicOutput output(path);
  {
    h5::Id file = layout::CreateReproducibleFile(output.temp_path());
    h5::WriteStringAttribute(file.get(), "format_name", kTruthFormatName);
    h5::WriteStringAttribute(file.get(), "format_version", kTruthFormatVersion);
    std::vector<std::string> ids;
    for (const RangefinderTruth& t : truth) ids.push_back(t.id);
    h5::Id group = h5::CreateGroup(file.get(), "rangefinders");
    h5::WriteStringArrayAttribute(group.get(), "ids", ids);
    for (const RangefinderTruth& t : truth) {
      const std::size_t n = std::size_t(t.width) * std::size_t(t.height);
      if (t.depth_mm.size() != n || t.projector_u.size() != n || t.projector_v.size() != n || t.flags.size() != n) {
        throw InternalError("truth of " + t.id + ": image sizes disagree");
      }
      h5::Id g = h5::CreateGroup(group.get(), t.id);
      h5::WriteInt32Attribute(g.get(), "width", t.width);
      h5::WriteInt32Attribute(g.get(), "height", t.height);
      layout::WriteTransform(g.get(), "world_from_camera", t.world_from_camera);
      layout::WriteTransform(g.get(), "camera_from_projector", t.camera_from_projector);
      WriteImage(g.get(), "depth_mm", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.width, t.height, t.depth_mm.data());
      WriteImage(g.get(), "projector_u", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.width, t.height, t.projector_u.data());
      WriteImage(g.get(), "projector_v", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.width, t.height, t.projector_v.data());
      WriteImage(g.get(), "flags", H5T_STD_U8LE, H5T_NATIVE_UINT8, t.width, t.height, t.flags.data());
    }
    layout::WriteProvenanceGroup(file.get(), provenance);
    h5::Check(H5Fclose(file.Release()), "close " + output.temp_path());
  }
  output.Commit();
}

std::vector<RangefinderTruth> ReadRangeTruth(const std::string& path) {
  h5::SilenceErrorPrinting();
  h5::Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file.valid()) throw InputError::At(path, "/", "not a readable HDF5 file");
  std::string problem;
  auto name = h5::ReadStringAttribute(file.get(), "format_name", &problem);
  if (!name || *name != kTruthFormatName) throw InputError::At(path, "/", "not a polescan capture truth file");
  h5::Id group(H5Gopen2(file.get(), "rangefinders", H5P_DEFAULT));
  if (!group.valid()) throw InputError::At(path, "/rangefinders", "required group is missing");
  auto ids = h5::ReadStringArrayAttribute(group.get(), "ids", &problem);
  if (!ids) throw InputError::At(path, "/rangefinders", problem);
  std::vector<RangefinderTruth> out;
  for (const std::string& id : *ids) {
    const std::string gpath = "/rangefinders/" + id;
    h5::Id g(H5Gopen2(group.get(), id.c_str(), H5P_DEFAULT));
    if (!g.valid()) throw InputError::At(path, gpath, "required group is missing");
    RangefinderTruth t;
    t.id = id;
    auto width = h5::ReadIntegerAttribute(g.get(), "width", &problem);
    auto height = h5::ReadIntegerAttribute(g.get(), "height", &problem);
    if (!width || !height || *width < 1 || *height < 1 || *width > 16384 || *height > 16384) {
      throw InputError::At(path, gpath, "bad width or height");
    }
    t.width = int(*width);
    t.height = int(*height);
    t.world_from_camera = ReadMatrix(path, g.get(), gpath, "world_from_camera");
    t.camera_from_projector = ReadMatrix(path, g.get(), gpath, "camera_from_projector");
    t.depth_mm = ReadImage<float>(path, g.get(), gpath, "depth_mm", H5T_NATIVE_FLOAT, t.width, t.height);
    t.projector_u = ReadImage<float>(path, g.get(), gpath, "projector_u", H5T_NATIVE_FLOAT, t.width, t.height);
    t.projector_v = ReadImage<float>(path, g.get(), gpath, "projector_v", H5T_NATIVE_FLOAT, t.width, t.height);
    t.flags = ReadImage<std::uint8_t>(path, g.get(), gpath, "flags", H5T_NATIVE_UINT8, t.width, t.height);
    out.push_back(std::move(t));
  }
  return out;
}

}  // namespace polescan
