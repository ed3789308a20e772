#include "polescan/bundle/internal/shared_layout.h"

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <limits>

#include "polescan/util/error.h"
#include "polescan/util/json.h"

namespace polescan::layout {

std::string Join(const std::string& parent, const std::string& name) {
  return parent == "/" ? "/" + name : parent + "/" + name;
}

std::string DimsText(const std::vector<hsize_t>& dims) {
  std::string text = "[";
  for (std::size_t i = 0; i < dims.size(); ++i) text += (i ? ", " : "") + std::to_string(dims[i]);
  return text + "]";
}

// ---- writing ---------------------------------------------------------------

h5::Id CreateReproducibleFile(const std::string& path) {
  // Superblock v2 and object headers v2 (HDF5 >= 1.8, 2008): metadata checksums.
  h5::Id fapl(h5::CheckId(H5Pcreate(H5P_FILE_ACCESS), "file access properties"));
  h5::Check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18), "libver bounds");
  // The root group's object header takes its properties from the file creation
  // list: no timestamps there either, or bytes would depend on the clock.
  h5::Id fcpl(h5::CheckId(H5Pcreate(H5P_FILE_CREATE), "file creation properties"));
  h5::Check(H5Pset_obj_track_times(fcpl.get(), false), "file creation properties");
  h5::KeepMetadataInHeaders(fcpl.get(), true);  // the root group's too
  return h5::Id(h5::CheckId(H5Fcreate(path.c_str(), H5F_ACC_EXCL, fcpl.get(), fapl.get()), "create " + path));
}

void WriteTransform(hid_t parent, const std::string& name, const Rigid3d& transform) {
  const Eigen::Matrix4d m = transform.ToMatrix();
  double data[16];
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) data[4 * i + j] = m(i, j);
  }
  h5::WriteFloat64Dataset(parent, name, {4, 4}, data);
}

namespace {

void WriteLens(hid_t group, const CameraModel& lens) {
  h5::WriteInt32Attribute(group, "width", lens.width);
  h5::WriteInt32Attribute(group, "height", lens.height);
  const Eigen::Matrix3d k = lens.K();
  double data[9];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) data[3 * i + j] = k(i, j);
  }
  h5::WriteFloat64Dataset(group, "K", {3, 3}, data);
  h5::WriteFloat64Dataset(group, "distortion", {5}, lens.distortion.data());
}

}  // namespace

void WriteCameraGroup(hid_t rangefinder, const CameraModel& camera, int bit_depth) {
  h5::Id group = h5::CreateGroup(rangefinder, "camera");
  h5::WriteStringAttribute(group.get(), "model", kCameraModelName);
  h5::WriteInt32Attribute(group.get(), "bit_depth", bit_depth);
  WriteLens(group.get(), camera);
}

void WriteProjectorGroup(hid_t rangefinder, const ProjectorModel& projector, const Rigid3d& camera_from_projector) {
  h5::Id group = h5::CreateGroup(rangefinder, "projector");
  h5::WriteStringAttribute(group.get(), "kind", ToString(projector.kind));
  h5::WriteStringAttribute(group.get(), "coded_axes", ToString(projector.coded_axes));
  h5::WriteStringAttribute(group.get(), "model", kCameraModelName);
  WriteLens(group.get(), projector.lens);
  WriteTransform(group.get(), "camera_from_projector", camera_from_projector);
}

void WriteProvenanceGroup(hid_t root, const Provenance& provenance) {
  h5::Id group = h5::CreateGroup(root, "provenance");
  h5::WriteStringAttribute(group.get(), "tool", provenance.tool);
  h5::WriteStringAttribute(group.get(), "version", provenance.version);
  h5::WriteStringAttribute(group.get(), "git_revision", provenance.git_revision);
  h5::WriteStringAttribute(group.get(), "options_json", CanonicalJson(provenance.options));
  h5::WriteStringAttribute(group.get(), "inputs_json", CanonicalJson(provenance.ToJson()["inputs"]));
}

h5::Id CreateChunkedDataset(hid_t parent, const std::string& name, hid_t file_type, const std::vector<hsize_t>& dims,
                            const std::vector<hsize_t>& chunk, bool shuffle, int deflate_level) {
  h5::Id dcpl = h5::DatasetCreationProperties();
  h5::Check(H5Pset_chunk(dcpl.get(), int(chunk.size()), chunk.data()), "chunk " + name);
  // Filter order on write: shuffle, deflate, then the checksum over the stored bytes.
  if (shuffle) h5::Check(H5Pset_shuffle(dcpl.get()), "shuffle " + name);
  if (deflate_level > 0) h5::Check(H5Pset_deflate(dcpl.get(), unsigned(deflate_level)), "deflate " + name);
  h5::Check(H5Pset_fletcher32(dcpl.get()), "fletcher32 " + name);
  h5::Id space(h5::CheckId(H5Screate_simple(int(dims.size()), dims.data(), nullptr), "dataspace " + name));
  return h5::Id(h5::CheckId(
      H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
      "create " + name));
}

// ---- reading ---------------------------------------------------------------

h5::Id OpenReadOnly(const std::string& path, ViolationSink& sink) {
  h5::SilenceErrorPrinting();
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    sink.Fail("/", "file does not exist");
    return h5::Id();
  }
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    const std::string cause = h5::ErrorStackText();
    sink.Fail("/", "not a readable HDF5 file (truncated, corrupt or another format)" +
                       (cause.empty() ? std::string() : ": " + cause));
    return h5::Id();
  }
  h5::Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file.valid()) {
    sink.Fail("/", "not a readable HDF5 file (truncated, corrupt or another format): " + h5::ErrorStackText());
  }
  return file;
}

std::optional<std::string> Parser::FormatIdentity(const char* name, int major_expected) {
  // Format identity first: nothing else can be trusted without it.
  auto format_name = String(file_, "/", "format_name");
  if (!format_name) return std::nullopt;
  if (*format_name != name) {
    Fail("/", "format_name \"" + *format_name + "\", expected \"" + name + "\"");
    return std::nullopt;
  }
  auto version = String(file_, "/", "format_version");
  if (!version) return std::nullopt;
  int major = -1, minor = -1, patch = -1;
  char extra = 0;
  if (std::sscanf(version->c_str(), "%d.%d.%d%c", &major, &minor, &patch, &extra) != 3 || major < 0 || minor < 0 ||
      patch < 0) {
    Fail("/", "format_version \"" + *version + "\" is not a semantic version MAJOR.MINOR.PATCH");
    return std::nullopt;
  }
  if (major != major_expected) {
    Fail("/", "format_version \"" + *version + "\": unsupported major version " + std::to_string(major) +
                  " (this reader knows " + std::to_string(major_expected) + ")");
    return std::nullopt;
  }
  return version;
}

void Parser::CheckLinks() {
  auto visit = [](hid_t, const char* name, const H5L_info_t* info, void* data) -> herr_t {
    auto* parser = static_cast<Parser*>(data);
    const std::string path = "/" + std::string(name);
    if (info->type == H5L_TYPE_EXTERNAL) {
      parser->bad_links_.insert(path);
      parser->Fail(path, "external link: the format allows no links to other files");
    } else if (info->type == H5L_TYPE_SOFT) {
      parser->bad_links_.insert(path);
      parser->Fail(path, "soft link: the format allows only plain (hard) links");
    } else if (info->type != H5L_TYPE_HARD) {
      parser->bad_links_.insert(path);
      parser->Fail(path, "user-defined link type: not allowed");
    }
    return 0;
  };
  if (H5Lvisit(file_, H5_INDEX_NAME, H5_ITER_INC, visit, this) < 0) {
    Fail("/", "cannot list the file's links: " + h5::ErrorStackText());
  }
}

std::optional<h5::Id> Parser::OpenGroup(hid_t parent, const std::string& parent_path, const std::string& name) {
  const std::string path = Join(parent_path, name);
  if (bad_links_.count(path)) return std::nullopt;
  const H5O_type_t type = h5::ObjectType(parent, name);
  if (type == H5O_TYPE_UNKNOWN) {
    Fail(path, "required group is missing");
    return std::nullopt;
  }
  if (type != H5O_TYPE_GROUP) {
    Fail(path, "must be a group");
    return std::nullopt;
  }
  h5::Id group(H5Gopen2(parent, name.c_str(), H5P_DEFAULT));
  if (!group.valid()) {
    Fail(path, "cannot open group: " + h5::ErrorStackText());
    return std::nullopt;
  }
  return group;
}

std::optional<h5::Id> Parser::OpenDataset(hid_t parent, const std::string& parent_path, const std::string& name) {
  const std::string path = Join(parent_path, name);
  if (bad_links_.count(path)) return std::nullopt;
  const H5O_type_t type = h5::ObjectType(parent, name);
  if (type == H5O_TYPE_UNKNOWN) {
    Fail(path, "required dataset is missing");
    return std::nullopt;
  }
  if (type != H5O_TYPE_DATASET) {
    Fail(path, "must be a dataset");
    return std::nullopt;
  }
  h5::Id dataset(H5Dopen2(parent, name.c_str(), H5P_DEFAULT));
  if (!dataset.valid()) {
    Fail(path, "cannot open dataset: " + h5::ErrorStackText());
    return std::nullopt;
  }
  // No dataset of the format may keep its data outside this file.
  h5::Id dcpl(H5Dget_create_plist(dataset.get()));
  const H5D_layout_t layout = H5Pget_layout(dcpl.get());
  if (layout == H5D_VIRTUAL) {
    Fail(path, "virtual dataset: the format allows no data in other files");
    return std::nullopt;
  }
  if (H5Pget_external_count(dcpl.get()) > 0) {
    Fail(path, "external storage: the format allows no data in other files");
    return std::nullopt;
  }
  return dataset;
}

std::optional<std::string> Parser::String(hid_t object, const std::string& path, const std::string& name) {
  std::string problem;
  auto v = h5::ReadStringAttribute(object, name, &problem);
  if (!v) Fail(path, problem);
  return v;
}

std::optional<std::vector<std::string>> Parser::Strings(hid_t object, const std::string& path,
                                                        const std::string& name) {
  std::string problem;
  auto v = h5::ReadStringArrayAttribute(object, name, &problem);
  if (!v) Fail(path, problem);
  return v;
}

std::optional<std::int64_t> Parser::Integer(hid_t object, const std::string& path, const std::string& name,
                                            std::int64_t lo, std::int64_t hi) {
  std::string problem;
  auto v = h5::ReadIntegerAttribute(object, name, &problem);
  if (!v) {
    Fail(path, problem);
  } else if (*v < lo || *v > hi) {
    Fail(path, name + " " + std::to_string(*v) + " outside " + std::to_string(lo) + ".." + std::to_string(hi));
    return std::nullopt;
  }
  return v;
}

std::optional<std::vector<double>> Parser::Floats(hid_t object, const std::string& path, const std::string& name,
                                                  std::size_t count) {
  std::string problem;
  auto v = h5::ReadFloat64ArrayAttribute(object, name, count, &problem);
  if (!v) Fail(path, problem);
  return v;
}

std::optional<std::vector<double>> Parser::FloatDataset(hid_t parent, const std::string& parent_path,
                                                        const std::string& name, const std::vector<hsize_t>& dims) {
  auto dataset = OpenDataset(parent, parent_path, name);
  if (!dataset) return std::nullopt;
  const std::string path = Join(parent_path, name);
  const h5::DatasetInfo info = h5::DescribeDataset(dataset->get());
  if (info.type_class != H5T_FLOAT || info.type_size != 8) {
    Fail(path, "dtype " + info.TypeName() + ", expected float64");
    return std::nullopt;
  }
  if (info.dims != dims) {
    Fail(path, "shape " + DimsText(info.dims) + ", expected " + DimsText(dims));
    return std::nullopt;
  }
  return h5::ReadAllFloat64(dataset->get());
}

std::optional<Rigid3d> Parser::Transform(hid_t parent, const std::string& parent_path, const std::string& name) {
  auto values = FloatDataset(parent, parent_path, name, {4, 4});
  if (!values) return std::nullopt;
  Eigen::Matrix4d m;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) m(i, j) = (*values)[std::size_t(4 * i + j)];
  }
  Rigid3d t;
  std::string why;
  if (!Rigid3d::FromMatrix(m, &t, &why)) {
    Fail(Join(parent_path, name), "not a rigid transform: " + why);
    return std::nullopt;
  }
  return t;
}

std::optional<CameraModel> Parser::Lens(hid_t group, const std::string& path, int max_side) {
  CameraModel lens;
  auto width = Integer(group, path, "width", 1, std::numeric_limits<std::int32_t>::max());
  auto height = Integer(group, path, "height", 1, std::numeric_limits<std::int32_t>::max());
  auto k = FloatDataset(group, path, "K", {3, 3});
  auto distortion = FloatDataset(group, path, "distortion", {5});
  if (!width || !height || !k || !distortion) return std::nullopt;
  if (*width > max_side || *height > max_side) {
    Fail(path, "image size " + std::to_string(*width) + " x " + std::to_string(*height) + " exceeds the limit of " +
                   std::to_string(max_side));
    return std::nullopt;
  }
  lens.width = int(*width);
  lens.height = int(*height);
  Eigen::Matrix3d kmat;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) kmat(i, j) = (*k)[std::size_t(3 * i + j)];
  }
  std::string why;
  if (!lens.SetK(kmat, &why)) {
    Fail(Join(path, "K"), why);
    return std::nullopt;
  }
  std::copy(distortion->begin(), distortion->end(), lens.distortion.begin());
  return lens;
}

bool Parser::CameraGroup(hid_t rangefinder, const std::string& path, CameraModel* camera, int* bit_depth) {
  const std::string camera_path = Join(path, "camera");
  auto group = OpenGroup(rangefinder, path, "camera");
  if (!group) return false;
  if (auto model = String(group->get(), camera_path, "model")) {
    if (*model != kCameraModelName) Fail(camera_path, "model \"" + *model + "\", expected \"" + kCameraModelName + "\"");
  }
  if (auto depth = Integer(group->get(), camera_path, "bit_depth", 1, 16)) *bit_depth = int(*depth);
  auto lens = Lens(group->get(), camera_path, kMaxImageSide);
  if (!lens) return false;
  *camera = *lens;
  return true;
}

void Parser::ProjectorGroup(hid_t rangefinder, const std::string& path, ProjectorModel* projector,
                            Rigid3d* camera_from_projector) {
  const std::string projector_path = Join(path, "projector");
  auto group = OpenGroup(rangefinder, path, "projector");
  if (!group) return;
  const hid_t pg = group->get();
  if (auto kind = String(pg, projector_path, "kind")) {
    if (!ProjectorKindFromString(*kind, &projector->kind)) {
      Fail(projector_path, "kind \"" + *kind + "\", expected \"laser-slit-scanner\" or \"projector\"");
    }
  }
  if (auto axes = String(pg, projector_path, "coded_axes")) {
    if (!CodedAxesFromString(*axes, &projector->coded_axes)) {
      Fail(projector_path, "coded_axes \"" + *axes + "\", expected \"u\", \"v\" or \"uv\"");
    }
  }
  if (auto lens = Lens(pg, projector_path, 65536)) projector->lens = *lens;
  if (auto t = Transform(pg, projector_path, "camera_from_projector")) *camera_from_projector = *t;
}

std::vector<std::string> Parser::RangefinderIds(hid_t rangefinders, std::size_t max) {
  std::vector<std::string> out;
  auto ids = Strings(rangefinders, kRangefindersGroup, "ids");
  if (!ids) return out;
  const std::vector<std::string> children = h5::ChildNames(rangefinders);
  const std::set<std::string> listed(ids->begin(), ids->end()), present(children.begin(), children.end());
  for (const std::string& child : children) {
    if (!listed.count(child)) Fail(Join(kRangefindersGroup, child), "not listed in " + std::string(kRangefindersGroup) + " ids");
  }
  if (ids->size() > max) {
    Fail(kRangefindersGroup, std::to_string(ids->size()) + " rangefinders, more than the limit of " + std::to_string(max));
    return out;
  }
  for (const std::string& id : *ids) {
    if (!present.count(id)) {
      Fail(Join(kRangefindersGroup, id), "listed in " + std::string(kRangefindersGroup) + " ids but missing");
      continue;
    }
    out.push_back(id);
  }
  return out;
}

void Parser::CheckStorage(hid_t dataset, const std::string& path, const std::vector<hsize_t>& expected_chunk,
                          const std::string& chunk_rule) {
  h5::Id dcpl(H5Dget_create_plist(dataset));
  if (H5Pget_layout(dcpl.get()) != H5D_CHUNKED) {
    Fail(path, "must be stored chunked (" + chunk_rule + ")");
    return;
  }
  std::vector<hsize_t> chunk(expected_chunk.size());
  if (H5Pget_chunk(dcpl.get(), int(chunk.size()), chunk.data()) != int(chunk.size()) || chunk != expected_chunk) {
    Fail(path, "chunk shape " + DimsText(chunk) + ", expected " + DimsText(expected_chunk) + " (" + chunk_rule + ")");
  }
  bool has_checksum = false;
  const int num_filters = H5Pget_nfilters(dcpl.get());
  for (int i = 0; i < num_filters; ++i) {
    unsigned flags = 0, config = 0;
    std::size_t num_values = 0;
    char name[64] = {0};
    const H5Z_filter_t filter = H5Pget_filter2(dcpl.get(), unsigned(i), &flags, &num_values, nullptr, sizeof name,
                                               name, &config);
    if (filter == H5Z_FILTER_FLETCHER32) {
      has_checksum = true;
    } else if (filter != H5Z_FILTER_DEFLATE && filter != H5Z_FILTER_SHUFFLE) {
      Fail(path, "filter " + std::to_string(int(filter)) + " (" + (name[0] ? std::string(name) : "unregistered") +
                     ") is not allowed: only deflate, shuffle and fletcher32, which every HDF5 library has");
    }
  }
  if (!has_checksum) Fail(path, "has no Fletcher32 checksum filter, which the format requires");
}

void Parser::ProvenanceGroup(Provenance* provenance) {
  auto group = OpenGroup(file_, "/", "provenance");
  if (!group) return;
  const hid_t p = group->get();
  if (auto v = String(p, kProvenanceGroup, "tool")) provenance->tool = *v;
  if (auto v = String(p, kProvenanceGroup, "version")) provenance->version = *v;
  std::string problem;
  if (auto v = h5::ReadStringAttribute(p, "git_revision", &problem)) provenance->git_revision = *v;
  for (const char* name : {"options_json", "inputs_json"}) {
    if (!h5::HasAttribute(p, name)) continue;
    auto v = String(p, kProvenanceGroup, name);
    if (!v) continue;
    try {
      const JsonDocument doc = JsonDocument::Parse(*v, name);
      if (std::string(name) == "options_json") {
        provenance->options = doc.json();
      } else {
        *provenance = Provenance::FromJson({{"tool", provenance->tool},
                                            {"version", provenance->version},
                                            {"git_revision", provenance->git_revision},
                                            {"options", provenance->options},
                                            {"inputs", doc.json()}});
      }
    } catch (const InputError&) {
      Fail(kProvenanceGroup, std::string(name) + " is not valid JSON");
    }
  }
}

}  // namespace polescan::layout
