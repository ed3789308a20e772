#include "polescan/bundle/internal/h5.h"

#include <algorithm>
#include <cstring>
#include <vector>

#include "polescan/util/error.h"

namespace polescan::h5 {

void SilenceErrorPrinting() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

namespace {

herr_t CollectError(unsigned n, const H5E_error2_t* error, void* client) {
  auto* messages = static_cast<std::vector<std::string>*>(client);
  (void)n;
  if (error->desc && *error->desc) messages->push_back(error->desc);
  return 0;
}

}  // namespace

std::string ErrorStackText() {
  std::vector<std::string> messages;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, CollectError, &messages);
  H5Eclear2(H5E_DEFAULT);
  // Upward: innermost first. The innermost two carry the cause.
  std::string text;
  for (std::size_t i = 0; i < messages.size() && i < 2; ++i) text += (i ? "; " : "") + messages[i];
  return text;
}

void Id::Reset() {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE: H5Fclose(id_); break;
    case H5I_GROUP: H5Gclose(id_); break;
    case H5I_DATASET: H5Dclose(id_); break;
    case H5I_DATASPACE: H5Sclose(id_); break;
    case H5I_DATATYPE: H5Tclose(id_); break;
    case H5I_ATTR: H5Aclose(id_); break;
    case H5I_GENPROP_LST: H5Pclose(id_); break;
    default: break;
  }
  id_ = H5I_INVALID_HID;
}

void Check(herr_t status, const std::string& what) {
  if (status < 0) throw InternalError(what + ": " + ErrorStackText());
}

hid_t CheckId(hid_t id, const std::string& what) {
  if (id < 0) throw InternalError(what + ": " + ErrorStackText());
  return id;
}

namespace {

// Strings are written fixed-length: UTF-8, as long as the longest value (at
// least one byte), NUL-padded. They then lie in the attribute itself, inside
// the object header that HDF5 checksums, or in the dataset's own data; a
// variable-length string lies in the global heap, which HDF5 never checks, and
// one corrupt byte there made libhdf5 dereference garbage (a segmentation
// fault in H5HG_read, issue 22). Readers still read variable-length strings,
// which format versions before capture 1.1, range 1.2 and truth 1.1 hold.
struct FixedStrings {
  Id type;
  std::vector<char> bytes;  // values.size() x size, NUL-padded
};

FixedStrings PackStrings(const std::vector<std::string>& values) {
  std::size_t size = 1;
  for (const std::string& v : values) {
    if (v.find('\0') != std::string::npos) throw InternalError("a string to write holds a NUL byte");
    size = std::max(size, v.size());
  }
  FixedStrings out{Id(CheckId(H5Tcopy(H5T_C_S1), "string type")), std::vector<char>(values.size() * size, '\0')};
  Check(H5Tset_size(out.type.get(), size), "string type");
  Check(H5Tset_strpad(out.type.get(), H5T_STR_NULLPAD), "string type");
  Check(H5Tset_cset(out.type.get(), H5T_CSET_UTF8), "string type");
  for (std::size_t i = 0; i < values.size(); ++i) std::copy(values[i].begin(), values[i].end(), out.bytes.begin() + std::ptrdiff_t(i * size));
  return out;
}

Id SimpleSpace(const std::vector<hsize_t>& dims) {
  if (dims.empty()) return Id(CheckId(H5Screate(H5S_SCALAR), "dataspace"));
  return Id(CheckId(H5Screate_simple(int(dims.size()), dims.data(), nullptr), "dataspace"));
}

void WriteAttribute(hid_t object, const std::string& name, hid_t type, const std::vector<hsize_t>& dims,
                    const void* data) {
  if (H5Aexists(object, name.c_str()) > 0) Check(H5Adelete(object, name.c_str()), "delete attribute " + name);
  Id space = SimpleSpace(dims);
  Id attribute(CheckId(H5Acreate2(object, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                       "create attribute " + name));
  Check(H5Awrite(attribute.get(), type, data), "write attribute " + name);
}

void WriteDataset(hid_t parent, const std::string& name, hid_t file_type, hid_t memory_type,
                  const std::vector<hsize_t>& dims, const void* data) {
  Id space = SimpleSpace(dims);
  Id dcpl = DatasetCreationProperties();
  Id dataset(CheckId(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                     "create dataset " + name));
  Check(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write dataset " + name);
}

}  // namespace

// Attributes and links stay in their object's header however many there are
// (HDF5's limit, 65535), never in "dense" storage: that is a fractal heap
// whose blocks HDF5 does not checksum, and a corrupt byte in a group's heap of
// links made libhdf5 free a garbage pointer (a mutated range bundle, whose
// rangefinder groups hold more than the default 8 links).
void KeepMetadataInHeaders(hid_t plist, bool links) {
  constexpr unsigned kMost = 65535;
  Check(H5Pset_attr_phase_change(plist, kMost, kMost), "compact attributes");
  if (links) Check(H5Pset_link_phase_change(plist, kMost, kMost), "compact links");
}

Id DatasetCreationProperties() {
  Id dcpl(CheckId(H5Pcreate(H5P_DATASET_CREATE), "dataset properties"));
  Check(H5Pset_obj_track_times(dcpl.get(), false), "dataset properties");
  KeepMetadataInHeaders(dcpl.get(), false);
  return dcpl;
}

Id CreateGroup(hid_t parent, const std::string& name) {
  Id gcpl(CheckId(H5Pcreate(H5P_GROUP_CREATE), "group properties"));
  Check(H5Pset_obj_track_times(gcpl.get(), false), "group properties");
  KeepMetadataInHeaders(gcpl.get(), true);
  return Id(CheckId(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), "create group " + name));
}

void WriteStringAttribute(hid_t object, const std::string& name, const std::string& value) {
  const FixedStrings strings = PackStrings({value});
  WriteAttribute(object, name, strings.type.get(), {}, strings.bytes.data());
}

void WriteStringArrayAttribute(hid_t object, const std::string& name, const std::vector<std::string>& values) {
  const FixedStrings strings = PackStrings(values);
  WriteAttribute(object, name, strings.type.get(), {hsize_t(values.size())}, strings.bytes.data());
}

void WriteInt32Attribute(hid_t object, const std::string& name, std::int32_t value) {
  WriteAttribute(object, name, H5T_STD_I32LE, {}, &value);
}

void WriteInt64Attribute(hid_t object, const std::string& name, std::int64_t value) {
  WriteAttribute(object, name, H5T_STD_I64LE, {}, &value);
}

void WriteFloat64Attribute(hid_t object, const std::string& name, double value) {
  WriteAttribute(object, name, H5T_IEEE_F64LE, {}, &value);
}

void WriteFloat64ArrayAttribute(hid_t object, const std::string& name, const std::vector<double>& values) {
  WriteAttribute(object, name, H5T_IEEE_F64LE, {hsize_t(values.size())}, values.data());
}

void WriteFloat64Dataset(hid_t parent, const std::string& name, const std::vector<hsize_t>& dims, const double* data) {
  WriteDataset(parent, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, dims, data);
}

void WriteInt32Dataset(hid_t parent, const std::string& name, const std::vector<std::int32_t>& values) {
  WriteDataset(parent, name, H5T_STD_I32LE, H5T_NATIVE_INT32, {hsize_t(values.size())}, values.data());
}

void WriteUint8Dataset(hid_t parent, const std::string& name, const std::vector<std::uint8_t>& values) {
  WriteDataset(parent, name, H5T_STD_U8LE, H5T_NATIVE_UINT8, {hsize_t(values.size())}, values.data());
}

void WriteStringDataset(hid_t parent, const std::string& name, const std::vector<std::string>& values) {
  const FixedStrings strings = PackStrings(values);
  WriteDataset(parent, name, strings.type.get(), strings.type.get(), {hsize_t(values.size())}, strings.bytes.data());
}

LinkKind GetLinkKind(hid_t parent, const std::string& name) {
  if (H5Lexists(parent, name.c_str(), H5P_DEFAULT) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return LinkKind::kMissing;
  }
  H5L_info_t info;
  if (H5Lget_info(parent, name.c_str(), &info, H5P_DEFAULT) < 0) {
    H5Eclear2(H5E_DEFAULT);
    return LinkKind::kMissing;
  }
  switch (info.type) {
    case H5L_TYPE_HARD: return LinkKind::kHard;
    case H5L_TYPE_SOFT: return LinkKind::kSoft;
    case H5L_TYPE_EXTERNAL: return LinkKind::kExternal;
    default: return LinkKind::kOther;
  }
}

H5O_type_t ObjectType(hid_t parent, const std::string& name) {
  if (GetLinkKind(parent, name) != LinkKind::kHard) return H5O_TYPE_UNKNOWN;
  H5O_info_t info;
  if (H5Oget_info_by_name2(parent, name.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) {
    H5Eclear2(H5E_DEFAULT);
    return H5O_TYPE_UNKNOWN;
  }
  return info.type;
}

bool HasAttribute(hid_t object, const std::string& name) {
  const htri_t exists = H5Aexists(object, name.c_str());
  if (exists < 0) H5Eclear2(H5E_DEFAULT);
  return exists > 0;
}

std::vector<std::string> ChildNames(hid_t group) {
  std::vector<std::string> names;
  H5G_info_t info;
  if (H5Gget_info(group, &info) < 0) {
    H5Eclear2(H5E_DEFAULT);
    return names;
  }
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t size = H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (size < 0) continue;
    std::string name(std::size_t(size), '\0');
    H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), std::size_t(size) + 1, H5P_DEFAULT);
    names.push_back(name);
  }
  return names;
}

namespace {

// Opens an attribute and describes its type and shape.
struct AttributeView {
  Id attribute, type, space;
  H5T_class_t type_class = H5T_NO_CLASS;
  int rank = 0;
  hssize_t num_elements = 0;
};

std::optional<AttributeView> OpenAttribute(hid_t object, const std::string& name, std::string* problem) {
  if (!HasAttribute(object, name)) {
    *problem = "attribute " + name + " is missing";
    return std::nullopt;
  }
  AttributeView view;
  view.attribute = Id(H5Aopen(object, name.c_str(), H5P_DEFAULT));
  if (!view.attribute.valid()) {
    *problem = "attribute " + name + " cannot be read: " + ErrorStackText();
    return std::nullopt;
  }
  view.type = Id(H5Aget_type(view.attribute.get()));
  view.space = Id(H5Aget_space(view.attribute.get()));
  view.type_class = H5Tget_class(view.type.get());
  view.rank = H5Sget_simple_extent_ndims(view.space.get());
  view.num_elements = H5Sget_simple_extent_npoints(view.space.get());
  return view;
}

std::optional<std::vector<std::string>> ReadStrings(const AttributeView& view, const std::string& name,
                                                    std::string* problem) {
  if (view.type_class != H5T_STRING) {
    *problem = "attribute " + name + " must be a string";
    return std::nullopt;
  }
  std::vector<std::string> out;
  const std::size_t n = std::size_t(view.num_elements);
  if (H5Tis_variable_str(view.type.get()) > 0) {
    std::vector<char*> pointers(n, nullptr);
    Id memory_type(H5Tcopy(H5T_C_S1));
    H5Tset_size(memory_type.get(), H5T_VARIABLE);
    H5Tset_cset(memory_type.get(), H5Tget_cset(view.type.get()));
    if (H5Aread(view.attribute.get(), memory_type.get(), pointers.data()) < 0) {
      *problem = "attribute " + name + " cannot be read: " + ErrorStackText();
      return std::nullopt;
    }
    for (char* p : pointers) out.push_back(p ? p : "");
    H5Dvlen_reclaim(memory_type.get(), view.space.get(), H5P_DEFAULT, pointers.data());
  } else {
    const std::size_t size = H5Tget_size(view.type.get());
    std::vector<char> buffer(size * n + 1, '\0');
    if (H5Aread(view.attribute.get(), view.type.get(), buffer.data()) < 0) {
      *problem = "attribute " + name + " cannot be read: " + ErrorStackText();
      return std::nullopt;
    }
    for (std::size_t i = 0; i < n; ++i) {
      std::string s(buffer.data() + i * size, size);
      s = s.substr(0, s.find('\0'));
      out.push_back(s);
    }
  }
  return out;
}

}  // namespace

std::optional<std::string> ReadStringAttribute(hid_t object, const std::string& name, std::string* problem) {
  auto view = OpenAttribute(object, name, problem);
  if (!view) return std::nullopt;
  if (view->rank != 0 && !(view->rank == 1 && view->num_elements == 1)) {
    *problem = "attribute " + name + " must be a single string";
    return std::nullopt;
  }
  auto strings = ReadStrings(*view, name, problem);
  if (!strings) return std::nullopt;
  return strings->front();
}

std::optional<std::vector<std::string>> ReadStringArrayAttribute(hid_t object, const std::string& name,
                                                                 std::string* problem) {
  auto view = OpenAttribute(object, name, problem);
  if (!view) return std::nullopt;
  if (view->rank != 1) {
    *problem = "attribute " + name + " must be a 1-D array of strings";
    return std::nullopt;
  }
  return ReadStrings(*view, name, problem);
}

std::optional<std::int64_t> ReadIntegerAttribute(hid_t object, const std::string& name, std::string* problem) {
  auto view = OpenAttribute(object, name, problem);
  if (!view) return std::nullopt;
  if (view->type_class != H5T_INTEGER || view->num_elements != 1) {
    *problem = "attribute " + name + " must be a single integer";
    return std::nullopt;
  }
  std::int64_t value = 0;
  if (H5Aread(view->attribute.get(), H5T_NATIVE_INT64, &value) < 0) {
    *problem = "attribute " + name + " cannot be read: " + ErrorStackText();
    return std::nullopt;
  }
  return value;
}

std::optional<double> ReadFloat64Attribute(hid_t object, const std::string& name, std::string* problem) {
  auto values = ReadFloat64ArrayAttribute(object, name, 1, problem);
  if (!values) return std::nullopt;
  return values->front();
}

std::optional<std::vector<double>> ReadFloat64ArrayAttribute(hid_t object, const std::string& name,
                                                             std::size_t count, std::string* problem) {
  auto view = OpenAttribute(object, name, problem);
  if (!view) return std::nullopt;
  if (view->type_class != H5T_FLOAT && view->type_class != H5T_INTEGER) {
    *problem = "attribute " + name + " must be numeric";
    return std::nullopt;
  }
  if (std::size_t(view->num_elements) != count) {
    *problem = "attribute " + name + " must have " + std::to_string(count) + " element" + (count == 1 ? "" : "s") +
               ", has " + std::to_string(view->num_elements);
    return std::nullopt;
  }
  std::vector<double> values(count);
  if (H5Aread(view->attribute.get(), H5T_NATIVE_DOUBLE, values.data()) < 0) {
    *problem = "attribute " + name + " cannot be read: " + ErrorStackText();
    return std::nullopt;
  }
  return values;
}

std::string DatasetInfo::TypeName() const {
  switch (type_class) {
    case H5T_INTEGER: return std::string(is_signed ? "int" : "uint") + std::to_string(8 * type_size);
    case H5T_FLOAT: return "float" + std::to_string(8 * type_size);
    case H5T_STRING: return "string";
    case H5T_COMPOUND: return "compound";
    case H5T_ENUM: return "enum";
    default: return "type class " + std::to_string(int(type_class));
  }
}

DatasetInfo DescribeDataset(hid_t dataset) {
  DatasetInfo info;
  Id type(H5Dget_type(dataset));
  Id space(H5Dget_space(dataset));
  info.type_class = H5Tget_class(type.get());
  info.type_size = H5Tget_size(type.get());
  if (info.type_class == H5T_INTEGER) info.is_signed = H5Tget_sign(type.get()) == H5T_SGN_2;
  if (info.type_class == H5T_STRING) info.is_variable_string = H5Tis_variable_str(type.get()) > 0;
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank > 0) {
    info.dims.resize(std::size_t(rank));
    H5Sget_simple_extent_dims(space.get(), info.dims.data(), nullptr);
  }
  return info;
}

std::vector<hsize_t> ChunkDims(hid_t dataset) {
  Id dcpl(H5Dget_create_plist(dataset));
  if (!dcpl.valid() || H5Pget_layout(dcpl.get()) != H5D_CHUNKED) {
    H5Eclear2(H5E_DEFAULT);
    return {};
  }
  std::vector<hsize_t> dims(32);
  const int rank = H5Pget_chunk(dcpl.get(), int(dims.size()), dims.data());
  if (rank < 0) {
    H5Eclear2(H5E_DEFAULT);
    return {};
  }
  dims.resize(std::size_t(rank));
  return dims;
}

std::vector<double> ReadAllFloat64(hid_t dataset) {
  Id space(H5Dget_space(dataset));
  std::vector<double> values(std::size_t(H5Sget_simple_extent_npoints(space.get())));
  Check(H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), "read dataset");
  return values;
}

std::vector<std::int64_t> ReadAllInt64(hid_t dataset) {
  Id space(H5Dget_space(dataset));
  std::vector<std::int64_t> values(std::size_t(H5Sget_simple_extent_npoints(space.get())));
  Check(H5Dread(dataset, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), "read dataset");
  return values;
}

std::vector<std::string> ReadAllStrings(hid_t dataset) {
  Id type(H5Dget_type(dataset));
  Id space(H5Dget_space(dataset));
  const std::size_t n = std::size_t(H5Sget_simple_extent_npoints(space.get()));
  std::vector<std::string> out;
  if (H5Tis_variable_str(type.get()) > 0) {
    std::vector<char*> pointers(n, nullptr);
    Id memory_type(H5Tcopy(H5T_C_S1));
    H5Tset_size(memory_type.get(), H5T_VARIABLE);
    H5Tset_cset(memory_type.get(), H5Tget_cset(type.get()));
    Check(H5Dread(dataset, memory_type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data()), "read strings");
    for (char* p : pointers) out.push_back(p ? p : "");
    H5Dvlen_reclaim(memory_type.get(), space.get(), H5P_DEFAULT, pointers.data());
  } else {
    const std::size_t size = H5Tget_size(type.get());
    std::vector<char> buffer(size * n + 1, '\0');
    Check(H5Dread(dataset, type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()), "read strings");
    for (std::size_t i = 0; i < n; ++i) {
      std::string s(buffer.data() + i * size, size);
      out.push_back(s.substr(0, s.find('\0')));
    }
  }
  return out;
}

}  // namespace polescan::h5
