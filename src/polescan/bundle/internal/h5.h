// Internal: thin RAII wrappers over the HDF5 C API. Only src/polescan/bundle
// includes this header; it is the only place in polescan that calls HDF5.
// HDF5 here is not thread-safe: use these from one thread at a time.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace polescan::h5 {

// Silences HDF5's own error printing (polescan reports errors itself).
void SilenceErrorPrinting();
// The innermost messages of the current HDF5 error stack, "" when empty.
std::string ErrorStackText();

// An owned HDF5 identifier, closed with the right H5*close on destruction.
class Id {
 public:
  Id() = default;
  explicit Id(hid_t id) : id_(id) {}
  ~Id() { Reset(); }
  Id(Id&& other) noexcept : id_(other.id_) { other.id_ = H5I_INVALID_HID; }
  Id& operator=(Id&& other) noexcept {
    if (this != &other) {
      Reset();
      id_ = other.id_;
      other.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void Reset();
  // Gives up ownership without closing.
  hid_t Release() {
    const hid_t id = id_;
    id_ = H5I_INVALID_HID;
    return id;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// Throws InternalError "<what>: <HDF5 error stack>" when status < 0.
void Check(herr_t status, const std::string& what);
hid_t CheckId(hid_t id, const std::string& what);

// ---- writing (every created object has time tracking off: reproducible bytes) ----
Id CreateGroup(hid_t parent, const std::string& name);
void WriteStringAttribute(hid_t object, const std::string& name, const std::string& value);
void WriteStringArrayAttribute(hid_t object, const std::string& name, const std::vector<std::string>& values);
void WriteInt32Attribute(hid_t object, const std::string& name, std::int32_t value);
void WriteInt64Attribute(hid_t object, const std::string& name, std::int64_t value);
void WriteFloat64Attribute(hid_t object, const std::string& name, double value);
void WriteFloat64ArrayAttribute(hid_t object, const std::string& name, const std::vector<double>& values);
// Small contiguous datasets.
void WriteFloat64Dataset(hid_t parent, const std::string& name, const std::vector<hsize_t>& dims, const double* data);
void WriteInt32Dataset(hid_t parent, const std::string& name, const std::vector<std::int32_t>& values);
void WriteUint8Dataset(hid_t parent, const std::string& name, const std::vector<std::uint8_t>& values);
void WriteStringDataset(hid_t parent, const std::string& name, const std::vector<std::string>& values);
// A dataset creation property list with time tracking off and its attributes
// kept in its header (KeepMetadataInHeaders).
Id DatasetCreationProperties();
// Keeps an object's attributes (and, with `links`, a group's or the root's links)
// in its checksummed header however many there are: no unchecksummed dense storage.
void KeepMetadataInHeaders(hid_t plist, bool links);

// ---- reading ----
enum class LinkKind { kMissing, kHard, kSoft, kExternal, kOther };
LinkKind GetLinkKind(hid_t parent, const std::string& name);
H5O_type_t ObjectType(hid_t parent, const std::string& name);  // H5O_TYPE_UNKNOWN when missing
bool HasAttribute(hid_t object, const std::string& name);
std::vector<std::string> ChildNames(hid_t group);  // in name order

// Attribute and dataset readers return std::nullopt and set *problem when the
// object is missing or has the wrong type or shape.
std::optional<std::string> ReadStringAttribute(hid_t object, const std::string& name, std::string* problem);
std::optional<std::vector<std::string>> ReadStringArrayAttribute(hid_t object, const std::string& name,
                                                                 std::string* problem);
std::optional<std::int64_t> ReadIntegerAttribute(hid_t object, const std::string& name, std::string* problem);
std::optional<double> ReadFloat64Attribute(hid_t object, const std::string& name, std::string* problem);
std::optional<std::vector<double>> ReadFloat64ArrayAttribute(hid_t object, const std::string& name,
                                                             std::size_t count, std::string* problem);

// Dataset description: type class, size, signedness, dims.
struct DatasetInfo {
  H5T_class_t type_class = H5T_NO_CLASS;
  std::size_t type_size = 0;
  bool is_signed = false;
  bool is_variable_string = false;
  std::vector<hsize_t> dims;
  std::string TypeName() const;  // "uint8", "float32", "string", ...
};
DatasetInfo DescribeDataset(hid_t dataset);
// The chunk shape of a chunked dataset; empty when it is not chunked.
std::vector<hsize_t> ChunkDims(hid_t dataset);
std::vector<double> ReadAllFloat64(hid_t dataset);
std::vector<std::int64_t> ReadAllInt64(hid_t dataset);
std::vector<std::string> ReadAllStrings(hid_t dataset);

}  // namespace polescan::h5
