// Reading and validating capture bundles. One parser serves both: the reader
// stops at the first violation (strict sink), the validator collects them all.
#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/bundle/h5.h"
#include "polescan/bundle/metadata_check.h"
#include "polescan/util/json.h"

namespace polescan {
namespace {

std::string Join(const std::string& parent, const std::string& name) {
  return parent == "/" ? "/" + name : parent + "/" + name;
}

std::string DimsText(const std::vector<hsize_t>& dims) {
  std::string text = "[";
  for (std::size_t i = 0; i < dims.size(); ++i) text += (i ? ", " : "") + std::to_string(dims[i]);
  return text + "]";
}

// Parses one file into CaptureMetadata, reporting every problem to the sink.
class Parser {
 public:
  Parser(hid_t file, ViolationSink& sink) : file_(file), sink_(sink) {}

  // Returns false when the file is too broken to go on (wrong format or major version).
  bool Parse(CaptureMetadata* m, std::vector<h5::Id>* frames, std::vector<h5::Id>* textures);

 private:
  void Fail(const std::string& path, const std::string& message) { sink_.Fail(path, message); }

  void CheckLinks();
  std::optional<h5::Id> OpenGroup(hid_t parent, const std::string& parent_path, const std::string& name);
  std::optional<h5::Id> OpenDataset(hid_t parent, const std::string& parent_path, const std::string& name);

  std::optional<std::string> String(hid_t object, const std::string& path, const std::string& name) {
    std::string problem;
    auto v = h5::ReadStringAttribute(object, name, &problem);
    if (!v) Fail(path, problem);
    return v;
  }
  std::optional<std::int64_t> Integer(hid_t object, const std::string& path, const std::string& name, std::int64_t lo,
                                      std::int64_t hi) {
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
  std::optional<std::vector<double>> Floats(hid_t object, const std::string& path, const std::string& name,
                                            std::size_t count) {
    std::string problem;
    auto v = h5::ReadFloat64ArrayAttribute(object, name, count, &problem);
    if (!v) Fail(path, problem);
    return v;
  }

  // A float64 dataset of the given shape.
  std::optional<std::vector<double>> FloatDataset(hid_t parent, const std::string& parent_path, const std::string& name,
                                                  const std::vector<hsize_t>& dims);
  std::optional<Rigid3d> Transform(hid_t parent, const std::string& parent_path, const std::string& name);
  std::optional<CameraModel> Lens(hid_t group, const std::string& path, int max_side);
  std::optional<PatternSequence> Sequence(hid_t parent, const std::string& parent_path, int* num_frames);
  // Chunked, no external storage, only built-in filters, Fletcher32 present.
  void CheckStorage(hid_t dataset, const std::string& path, const std::vector<hsize_t>& expected_chunk);

  hid_t file_;
  ViolationSink& sink_;
  std::set<std::string> bad_links_;
};

void Parser::CheckLinks() {
  struct Context {
    Parser* parser;
  } context{this};
  auto visit = [](hid_t, const char* name, const H5L_info_t* info, void* data) -> herr_t {
    auto* c = static_cast<Context*>(data);
    const std::string path = "/" + std::string(name);
    if (info->type == H5L_TYPE_EXTERNAL) {
      c->parser->bad_links_.insert(path);
      c->parser->Fail(path, "external link: the format allows no links to other files");
    } else if (info->type == H5L_TYPE_SOFT) {
      c->parser->bad_links_.insert(path);
      c->parser->Fail(path, "soft link: the format allows only plain (hard) links");
    } else if (info->type != H5L_TYPE_HARD) {
      c->parser->bad_links_.insert(path);
      c->parser->Fail(path, "user-defined link type: not allowed");
    }
    return 0;
  };
  if (H5Lvisit(file_, H5_INDEX_NAME, H5_ITER_INC, visit, &context) < 0) {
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

std::optional<PatternSequence> Parser::Sequence(hid_t parent, const std::string& parent_path, int* num_frames) {
  auto group = OpenGroup(parent, parent_path, "sequence");
  if (!group) return std::nullopt;
  const std::string path = Join(parent_path, "sequence");
  // Per-frame columns; all must have the same length.
  std::optional<std::size_t> length;
  bool ok = true;
  auto column = [&](const std::string& name, H5T_class_t type_class) -> std::optional<h5::Id> {
    auto dataset = OpenDataset(group->get(), path, name);
    if (!dataset) {
      ok = false;
      return std::nullopt;
    }
    const h5::DatasetInfo info = h5::DescribeDataset(dataset->get());
    if (info.type_class != type_class) {
      Fail(Join(path, name), "dtype " + info.TypeName() + ", expected " +
                                 (type_class == H5T_STRING ? "string" : type_class == H5T_FLOAT ? "float64" : "integer"));
      ok = false;
      return std::nullopt;
    }
    if (info.dims.size() != 1) {
      Fail(Join(path, name), "shape " + DimsText(info.dims) + ", expected [frame]");
      ok = false;
      return std::nullopt;
    }
    if (length && *length != info.dims[0]) {
      Fail(Join(path, name), "length " + std::to_string(info.dims[0]) + " differs from the other sequence columns (" +
                                 std::to_string(*length) + ")");
      ok = false;
      return std::nullopt;
    }
    length = info.dims[0];
    if (info.dims[0] > hsize_t(kMaxFrames)) {
      Fail(Join(path, name), std::to_string(info.dims[0]) + " frames, more than the limit of " +
                                 std::to_string(kMaxFrames));
      ok = false;
      return std::nullopt;
    }
    return dataset;
  };
  auto role = column("role", H5T_STRING);
  auto axis = column("axis", H5T_STRING);
  auto bit = column("bit", H5T_INTEGER);
  auto inverse = column("inverse", H5T_INTEGER);
  auto phase = column("phase_rad", H5T_FLOAT);
  auto period = column("period_px", H5T_FLOAT);
  auto name = column("name", H5T_STRING);
  auto axes_group = OpenGroup(group->get(), path, "axes");
  if (!ok || !axes_group) return std::nullopt;

  PatternSequence sequence;
  const std::vector<std::string> roles = h5::ReadAllStrings(role->get());
  const std::vector<std::string> axes = h5::ReadAllStrings(axis->get());
  const std::vector<std::int64_t> bits = h5::ReadAllInt64(bit->get());
  const std::vector<std::int64_t> inverses = h5::ReadAllInt64(inverse->get());
  const std::vector<double> phases = h5::ReadAllFloat64(phase->get());
  const std::vector<double> periods = h5::ReadAllFloat64(period->get());
  const std::vector<std::string> names = h5::ReadAllStrings(name->get());
  for (std::size_t f = 0; f < roles.size(); ++f) {
    FrameSpec spec;
    if (!FrameRoleFromString(roles[f], &spec.role)) {
      Fail(Join(path, "role"), "frame " + std::to_string(f) + ": unknown role \"" + roles[f] +
                                   "\" (white, black, gray_code, binary_code, phase_shift, other)");
      return std::nullopt;
    }
    if (!PatternAxisFromString(axes[f], &spec.axis)) {
      Fail(Join(path, "axis"), "frame " + std::to_string(f) + ": unknown axis \"" + axes[f] + "\" (u, v or empty)");
      return std::nullopt;
    }
    if (inverses[f] != 0 && inverses[f] != 1) {
      Fail(Join(path, "inverse"), "frame " + std::to_string(f) + ": must be 0 or 1");
      return std::nullopt;
    }
    spec.bit = int(std::clamp<std::int64_t>(bits[f], -1, 1 << 20));
    spec.inverse = inverses[f] == 1;
    spec.phase_rad = phases[f];
    spec.period_px = periods[f];
    spec.name = names[f];
    sequence.frames.push_back(spec);
  }
  const std::string axes_path = Join(path, "axes");
  for (const std::string& axis_name : h5::ChildNames(axes_group->get())) {
    const std::string axis_path = Join(axes_path, axis_name);
    AxisCoding coding;
    if (axis_name != "u" && axis_name != "v") {
      Fail(axis_path, "an axis group must be named u or v");
      return std::nullopt;
    }
    PatternAxisFromString(axis_name, &coding.axis);
    auto axis_group = OpenGroup(axes_group->get(), axes_path, axis_name);
    if (!axis_group) return std::nullopt;
    auto code_bits = Integer(axis_group->get(), axis_path, "code_bits", 1, 16);
    auto width = Floats(axis_group->get(), axis_path, "stripe_width_px", 1);
    auto offset = Floats(axis_group->get(), axis_path, "offset_px", 1);
    if (!code_bits || !width || !offset) return std::nullopt;
    coding.code_bits = int(*code_bits);
    coding.stripe_width_px = width->front();
    coding.offset_px = offset->front();
    sequence.axes.push_back(coding);
  }
  *num_frames = int(sequence.frames.size());
  return sequence;
}

void Parser::CheckStorage(hid_t dataset, const std::string& path, const std::vector<hsize_t>& expected_chunk) {
  h5::Id dcpl(H5Dget_create_plist(dataset));
  if (H5Pget_layout(dcpl.get()) != H5D_CHUNKED) {
    Fail(path, "must be stored chunked (one chunk per frame)");
    return;
  }
  std::vector<hsize_t> chunk(expected_chunk.size());
  if (H5Pget_chunk(dcpl.get(), int(chunk.size()), chunk.data()) != int(chunk.size()) || chunk != expected_chunk) {
    Fail(path, "chunk shape " + DimsText(chunk) + ", expected " + DimsText(expected_chunk));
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

bool Parser::Parse(CaptureMetadata* m, std::vector<h5::Id>* frames, std::vector<h5::Id>* textures) {
  const hid_t root = file_;
  // Format identity first: nothing else can be trusted without it.
  auto format_name = String(root, "/", "format_name");
  if (!format_name) return false;
  if (*format_name != kCaptureFormatName) {
    Fail("/", "format_name \"" + *format_name + "\", expected \"" + kCaptureFormatName + "\"");
    return false;
  }
  auto version = String(root, "/", "format_version");
  if (!version) return false;
  int major = -1, minor = -1, patch = -1;
  char extra = 0;
  if (std::sscanf(version->c_str(), "%d.%d.%d%c", &major, &minor, &patch, &extra) != 3 || major < 0 || minor < 0 ||
      patch < 0) {
    Fail("/", "format_version \"" + *version + "\" is not a semantic version MAJOR.MINOR.PATCH");
    return false;
  }
  if (major != kCaptureFormatMajor) {
    Fail("/", "format_version \"" + *version + "\": unsupported major version " + std::to_string(major) +
                  " (this reader knows " + std::to_string(kCaptureFormatMajor) + ")");
    return false;
  }
  m->header.format_version = *version;
  CheckLinks();

  auto text = [&](const std::string& name, std::string* out) {
    if (auto v = String(root, "/", name)) *out = *v;
  };
  text("created_utc", &m->header.created_utc);
  text("writer", &m->header.writer);
  text("subject_id", &m->header.subject_id);
  text("session_id", &m->header.session_id);
  text("rig_id", &m->header.rig_id);
  if (auto kind = String(root, "/", "kind")) {
    if (*kind == "subject") m->header.kind = CaptureKind::kSubject;
    else if (*kind == "calibration-target") m->header.kind = CaptureKind::kCalibrationTarget;
    else Fail("/", "kind \"" + *kind + "\", expected \"subject\" or \"calibration-target\"");
  }

  // /rig
  if (auto rig = OpenGroup(root, "/", "rig")) {
    if (auto id = String(rig->get(), kRigGroup, "rig_id")) {
      if (*id != m->header.rig_id) Fail(kRigGroup, "rig_id \"" + *id + "\" differs from the root's \"" + m->header.rig_id + "\"");
    }
    if (auto slots = Integer(rig->get(), kRigGroup, "num_time_slots", 1, 256)) m->num_time_slots = int(*slots);
    if (auto json = String(rig->get(), kRigGroup, "description_json")) m->rig_description_json = *json;
    if (auto poles = OpenGroup(rig->get(), kRigGroup, "poles")) {
      for (const std::string& id : h5::ChildNames(poles->get())) {
        const std::string path = Join(kPolesGroup, id);
        auto pole_group = OpenGroup(poles->get(), kPolesGroup, id);
        if (!pole_group) continue;
        Pole p;
        p.id = id;
        auto position = Floats(pole_group->get(), path, "position_mm", 2);
        auto heading = Floats(pole_group->get(), path, "heading_rad", 1);
        auto width = Floats(pole_group->get(), path, "width_mm", 1);
        auto depth = Floats(pole_group->get(), path, "depth_mm", 1);
        auto height = Floats(pole_group->get(), path, "height_mm", 1);
        if (!position || !heading || !width || !depth || !height) continue;
        p.position_mm = Eigen::Vector2d((*position)[0], (*position)[1]);
        p.heading_rad = heading->front();
        p.width_mm = width->front();
        p.depth_mm = depth->front();
        p.height_mm = height->front();
        m->poles.push_back(p);
      }
    }
  }

  // /rangefinders
  if (auto group = OpenGroup(root, "/", "rangefinders")) {
    std::string problem;
    auto ids = h5::ReadStringArrayAttribute(group->get(), "ids", &problem);
    const std::vector<std::string> children = h5::ChildNames(group->get());
    if (!ids) {
      Fail(kRangefindersGroup, problem);
    } else {
      const std::set<std::string> listed(ids->begin(), ids->end()), present(children.begin(), children.end());
      for (const std::string& child : children) {
        if (!listed.count(child)) Fail(Join(kRangefindersGroup, child), "not listed in " + std::string(kRangefindersGroup) + " ids");
      }
      if (ids->size() > std::size_t(kMaxRangefinders)) {
        Fail(kRangefindersGroup, std::to_string(ids->size()) + " rangefinders, more than the limit of " +
                                     std::to_string(kMaxRangefinders));
        ids->clear();
      }
      for (const std::string& id : *ids) {
        const std::string path = Join(kRangefindersGroup, id);
        if (!present.count(id)) {
          Fail(path, "listed in " + std::string(kRangefindersGroup) + " ids but missing");
          continue;
        }
        auto rf_group = OpenGroup(group->get(), kRangefindersGroup, id);
        if (!rf_group) continue;
        const hid_t g = rf_group->get();
        RangefinderCapture rf;
        rf.id = id;
        if (auto pole = String(g, path, "pole")) rf.pole = *pole;
        if (auto slot = Integer(g, path, "time_slot", 0, 255)) rf.time_slot = int(*slot);
        bool complete = true;
        const std::string camera_path = Join(path, "camera");
        if (auto camera = OpenGroup(g, path, "camera")) {
          if (auto model = String(camera->get(), camera_path, "model")) {
            if (*model != kCameraModelName) Fail(camera_path, "model \"" + *model + "\", expected \"" + kCameraModelName + "\"");
          }
          if (auto depth = Integer(camera->get(), camera_path, "bit_depth", 1, 16)) rf.bit_depth = int(*depth);
          if (auto lens = Lens(camera->get(), camera_path, kMaxImageSide)) rf.camera = *lens;
          else complete = false;
        } else {
          complete = false;
        }
        const std::string projector_path = Join(path, "projector");
        if (auto projector = OpenGroup(g, path, "projector")) {
          const hid_t pg = projector->get();
          if (auto kind = String(pg, projector_path, "kind")) {
            if (!ProjectorKindFromString(*kind, &rf.projector.kind)) {
              Fail(projector_path, "kind \"" + *kind + "\", expected \"laser-slit-scanner\" or \"projector\"");
            }
          }
          if (auto axes = String(pg, projector_path, "coded_axes")) {
            if (!CodedAxesFromString(*axes, &rf.projector.coded_axes)) {
              Fail(projector_path, "coded_axes \"" + *axes + "\", expected \"u\", \"v\" or \"uv\"");
            }
          }
          if (auto lens = Lens(pg, projector_path, 65536)) rf.projector.lens = *lens;
          if (auto t = Transform(pg, projector_path, "camera_from_projector")) rf.camera_from_projector = *t;
        }
        if (auto t = Transform(g, path, "nominal_world_from_camera")) rf.nominal_world_from_camera = *t;
        int sequence_frames = -1;
        if (auto sequence = Sequence(g, path, &sequence_frames)) rf.sequence = *sequence;
        const std::vector<hsize_t> per_frame = {hsize_t(std::max(sequence_frames, 0))};
        if (sequence_frames >= 0) {
          if (auto t = OpenDataset(g, path, "timestamps_s")) {
            const h5::DatasetInfo info = h5::DescribeDataset(t->get());
            if (info.type_class != H5T_FLOAT || info.dims.size() != 1) Fail(Join(path, "timestamps_s"), "must be a 1-D float64 dataset");
            else rf.timestamps_s = h5::ReadAllFloat64(t->get());
          }
          if (auto e = OpenDataset(g, path, "exposure_s")) {
            const h5::DatasetInfo info = h5::DescribeDataset(e->get());
            if (info.type_class != H5T_FLOAT || info.dims.size() != 1) Fail(Join(path, "exposure_s"), "must be a 1-D float64 dataset");
            else rf.exposure_s = h5::ReadAllFloat64(e->get());
          }
        } else {
          complete = false;
        }
        // The pattern stack.
        const std::string frames_path = Join(path, "frames");
        h5::Id frames_dataset;
        if (auto d = OpenDataset(g, path, "frames")) {
          const h5::DatasetInfo info = h5::DescribeDataset(d->get());
          const bool integer = info.type_class == H5T_INTEGER && !info.is_signed;
          if (!integer || (info.type_size != 1 && info.type_size != 2)) {
            Fail(frames_path, "dtype " + info.TypeName() + ", expected uint8 or uint16");
          } else if (info.dims.size() != 3) {
            Fail(frames_path, "shape " + DimsText(info.dims) + ", expected [frame, row, column]");
          } else if (info.dims[0] > hsize_t(kMaxFrames)) {
            Fail(frames_path, std::to_string(info.dims[0]) + " frames, more than the limit of " + std::to_string(kMaxFrames));
          } else if (info.dims[1] > hsize_t(kMaxImageSide) || info.dims[2] > hsize_t(kMaxImageSide)) {
            Fail(frames_path, "shape " + DimsText(info.dims) + " exceeds the limit of " + std::to_string(kMaxImageSide) +
                                  " pixels a side");
          } else if (complete && (info.dims[1] != hsize_t(rf.camera.height) || info.dims[2] != hsize_t(rf.camera.width))) {
            Fail(frames_path, "shape " + DimsText(info.dims) + " does not match the camera's " +
                                  std::to_string(rf.camera.width) + " x " + std::to_string(rf.camera.height));
          } else if (complete && info.dims[0] != hsize_t(sequence_frames)) {
            Fail(frames_path, std::to_string(info.dims[0]) + " frames, but the sequence describes " +
                                  std::to_string(sequence_frames));
          } else if ((info.type_size == 1) != (rf.bit_depth <= 8)) {
            Fail(frames_path, "dtype " + info.TypeName() + " does not fit camera bit_depth " + std::to_string(rf.bit_depth));
          } else {
            CheckStorage(d->get(), frames_path, {1, info.dims[1], info.dims[2]});
            frames_dataset = std::move(*d);
          }
        }
        const std::string texture_path = Join(path, "texture");
        h5::Id texture_dataset;
        if (auto d = OpenDataset(g, path, "texture")) {
          const h5::DatasetInfo info = h5::DescribeDataset(d->get());
          const std::size_t expected_size = rf.bit_depth <= 8 ? 1 : 2;
          if (info.type_class != H5T_INTEGER || info.is_signed || info.type_size != expected_size) {
            Fail(texture_path, "dtype " + info.TypeName() + ", expected " + (expected_size == 1 ? "uint8" : "uint16") +
                                   " like the stack");
          } else if (info.dims.size() != 3 || (info.dims[2] != 1 && info.dims[2] != 3) ||
                     (complete && (info.dims[0] != hsize_t(rf.camera.height) || info.dims[1] != hsize_t(rf.camera.width)))) {
            Fail(texture_path, "shape " + DimsText(info.dims) + ", expected [" + std::to_string(rf.camera.height) + ", " +
                                   std::to_string(rf.camera.width) + ", 1 or 3]");
          } else {
            rf.texture_channels = int(info.dims[2]);
            CheckStorage(d->get(), texture_path, info.dims);
            texture_dataset = std::move(*d);
          }
        }
        frames->push_back(std::move(frames_dataset));
        textures->push_back(std::move(texture_dataset));
        m->rangefinders.push_back(std::move(rf));
      }
    }
  }

  // /provenance
  if (auto provenance = OpenGroup(root, "/", "provenance")) {
    const hid_t p = provenance->get();
    if (auto v = String(p, kProvenanceGroup, "tool")) m->provenance.tool = *v;
    if (auto v = String(p, kProvenanceGroup, "version")) m->provenance.version = *v;
    std::string problem;
    if (auto v = h5::ReadStringAttribute(p, "git_revision", &problem)) m->provenance.git_revision = *v;
    for (const char* name : {"options_json", "inputs_json"}) {
      if (!h5::HasAttribute(p, name)) continue;
      auto v = String(p, kProvenanceGroup, name);
      if (!v) continue;
      try {
        const JsonDocument doc = JsonDocument::Parse(*v, name);
        if (std::string(name) == "options_json") {
          m->provenance.options = doc.json();
        } else {
          m->provenance = Provenance::FromJson({{"tool", m->provenance.tool},
                                                {"version", m->provenance.version},
                                                {"git_revision", m->provenance.git_revision},
                                                {"options", m->provenance.options},
                                                {"inputs", doc.json()}});
        }
      } catch (const InputError&) {
        Fail(kProvenanceGroup, std::string(name) + " is not valid JSON");
      }
    }
  }

  if (sink_.ok()) CheckMetadataSemantics(*m, sink_);
  return true;
}

// Opens a file read-only; a failure is one violation at "/".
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

// Reads one frame of a stack into `out` (T's native type).
template <typename T>
bool ReadFrameInto(hid_t dataset, int frame, int height, int width, T* out, std::string* problem) {
  h5::Id file_space(H5Dget_space(dataset));
  const hsize_t start[3] = {hsize_t(frame), 0, 0};
  const hsize_t count[3] = {1, hsize_t(height), hsize_t(width)};
  if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr) < 0) {
    *problem = h5::ErrorStackText();
    return false;
  }
  h5::Id memory_space(H5Screate_simple(3, count, nullptr));
  const hid_t memory_type = sizeof(T) == 1 ? H5T_NATIVE_UINT8 : H5T_NATIVE_UINT16;
  if (H5Dread(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, out) < 0) {
    *problem = h5::ErrorStackText();
    return false;
  }
  return true;
}

std::string ChunkReadMessage(const std::string& cause) {
  return "data cannot be read (" + cause + "): the stored bytes fail their Fletcher32 checksum or are corrupt";
}

}  // namespace

std::vector<Violation> ValidateCaptureBundle(const std::string& path, const ValidationOptions& options) {
  ViolationSink sink(path, /*strict=*/false);
  h5::Id file = OpenReadOnly(path, sink);
  if (!file.valid()) return sink.violations();
  CaptureMetadata metadata;
  std::vector<h5::Id> frames, textures;
  Parser parser(file.get(), sink);
  if (!parser.Parse(&metadata, &frames, &textures)) return sink.violations();
  if (options.read_all_data) {
    for (std::size_t r = 0; r < metadata.rangefinders.size(); ++r) {
      const RangefinderCapture& rf = metadata.rangefinders[r];
      const std::string base = RangefinderPath(rf.id);
      if (frames[r].valid()) {
        const h5::DatasetInfo info = h5::DescribeDataset(frames[r].get());
        const int n = int(info.dims[0]), height = int(info.dims[1]), width = int(info.dims[2]);
        std::vector<std::uint16_t> buffer(std::size_t(height) * std::size_t(width));
        for (int f = 0; f < n; ++f) {
          std::string problem;
          if (!ReadFrameInto(frames[r].get(), f, height, width, buffer.data(), &problem)) {
            sink.Fail(base + "/frames", "frame " + std::to_string(f) + ": " + ChunkReadMessage(problem));
          }
        }
      }
      if (textures[r].valid()) {
        const h5::DatasetInfo info = h5::DescribeDataset(textures[r].get());
        std::vector<std::uint16_t> buffer(std::size_t(info.dims[0] * info.dims[1] * info.dims[2]));
        if (H5Dread(textures[r].get(), H5T_NATIVE_UINT16, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()) < 0) {
          sink.Fail(base + "/texture", ChunkReadMessage(h5::ErrorStackText()));
        }
      }
    }
  }
  return sink.violations();
}

struct CaptureReader::Impl {
  std::string path;
  h5::Id file;
  CaptureMetadata metadata;
  std::vector<h5::Id> frames;
  std::vector<h5::Id> textures;
};

CaptureReader::CaptureReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  ViolationSink sink(path, /*strict=*/true);
  impl_->file = OpenReadOnly(path, sink);
  Parser parser(impl_->file.get(), sink);
  parser.Parse(&impl_->metadata, &impl_->frames, &impl_->textures);
}

CaptureReader::~CaptureReader() {
  if (!impl_) return;
  impl_->frames.clear();
  impl_->textures.clear();
}

const std::string& CaptureReader::path() const { return impl_->path; }
const CaptureMetadata& CaptureReader::metadata() const { return impl_->metadata; }

namespace {

template <typename T>
void RequireReadableAs(const std::string& file, const RangefinderCapture& rf, const char* what) {
  if (sizeof(T) == 1 && rf.pixel_type() == PixelType::kUint16) {
    throw InputError::At(file, RangefinderPath(rf.id) + "/" + what,
                         "a uint16 stack cannot be read as 8-bit without losing samples");
  }
}

}  // namespace

template <typename T>
Image<T> CaptureReader::ReadFrame(int rangefinder, int frame) const {
  const RangefinderCapture& rf = impl_->metadata.rangefinders.at(std::size_t(rangefinder));
  RequireReadableAs<T>(impl_->path, rf, "frames");
  if (frame < 0 || frame >= rf.num_frames()) throw InternalError("ReadFrame: frame index out of range");
  Image<T> image(rf.camera.width, rf.camera.height, 1);
  std::string problem;
  if (!ReadFrameInto(impl_->frames[std::size_t(rangefinder)].get(), frame, rf.camera.height, rf.camera.width,
                     image.data.data(), &problem)) {
    throw InputError::At(impl_->path, RangefinderPath(rf.id) + "/frames",
                         "frame " + std::to_string(frame) + ": " + ChunkReadMessage(problem));
  }
  return image;
}

template <typename T>
std::vector<T> CaptureReader::ReadStack(int rangefinder) const {
  const RangefinderCapture& rf = impl_->metadata.rangefinders.at(std::size_t(rangefinder));
  RequireReadableAs<T>(impl_->path, rf, "frames");
  const std::size_t frame_size = std::size_t(rf.camera.width) * std::size_t(rf.camera.height);
  std::vector<T> stack(frame_size * std::size_t(rf.num_frames()));
  for (int f = 0; f < rf.num_frames(); ++f) {
    std::string problem;
    if (!ReadFrameInto(impl_->frames[std::size_t(rangefinder)].get(), f, rf.camera.height, rf.camera.width,
                       stack.data() + frame_size * std::size_t(f), &problem)) {
      throw InputError::At(impl_->path, RangefinderPath(rf.id) + "/frames",
                           "frame " + std::to_string(f) + ": " + ChunkReadMessage(problem));
    }
  }
  return stack;
}

template <typename T>
Image<T> CaptureReader::ReadTexture(int rangefinder) const {
  const RangefinderCapture& rf = impl_->metadata.rangefinders.at(std::size_t(rangefinder));
  RequireReadableAs<T>(impl_->path, rf, "texture");
  Image<T> image(rf.camera.width, rf.camera.height, rf.texture_channels);
  const hid_t memory_type = sizeof(T) == 1 ? H5T_NATIVE_UINT8 : H5T_NATIVE_UINT16;
  if (H5Dread(impl_->textures[std::size_t(rangefinder)].get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT,
              image.data.data()) < 0) {
    throw InputError::At(impl_->path, RangefinderPath(rf.id) + "/texture", ChunkReadMessage(h5::ErrorStackText()));
  }
  return image;
}

StackStorage CaptureReader::stack_storage(int rangefinder) const {
  const RangefinderCapture& rf = impl_->metadata.rangefinders.at(std::size_t(rangefinder));
  StackStorage s;
  s.logical_bytes = std::uint64_t(rf.num_frames()) * std::uint64_t(rf.camera.width) * std::uint64_t(rf.camera.height) *
                    (rf.pixel_type() == PixelType::kUint8 ? 1 : 2);
  s.stored_bytes = H5Dget_storage_size(impl_->frames[std::size_t(rangefinder)].get());
  return s;
}

std::uint64_t CaptureReader::file_size() const {
  hsize_t size = 0;
  H5Fget_filesize(impl_->file.get(), &size);
  return size;
}

template Image<std::uint8_t> CaptureReader::ReadFrame<std::uint8_t>(int, int) const;
template Image<std::uint16_t> CaptureReader::ReadFrame<std::uint16_t>(int, int) const;
template std::vector<std::uint8_t> CaptureReader::ReadStack<std::uint8_t>(int) const;
template std::vector<std::uint16_t> CaptureReader::ReadStack<std::uint16_t>(int) const;
template Image<std::uint8_t> CaptureReader::ReadTexture<std::uint8_t>(int) const;
template Image<std::uint16_t> CaptureReader::ReadTexture<std::uint16_t>(int) const;

}  // namespace polescan
