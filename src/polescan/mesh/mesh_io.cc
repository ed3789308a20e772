#include "polescan/mesh/mesh_io.h"
#include "polescan/mesh/point_cloud.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

void AddPolygon(TriangleMesh* mesh, const std::vector<int>& polygon) {
  for (std::size_t k = 1; k + 1 < polygon.size(); ++k) mesh->faces.push_back({polygon[0], polygon[k], polygon[k + 1]});
}

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParsePlyType(const std::string& name, PlyType* type) {
  static const std::pair<const char*, PlyType> kTypes[] = {
      {"char", PlyType::kInt8},     {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},   {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},   {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const auto& [text, t] : kTypes) {
    if (name == text) {
      *type = t;
      return true;
    }
  }
  return false;
}

int PlyTypeSize(PlyType t) {
  switch (t) {
    case PlyType::kInt8: case PlyType::kUint8: return 1;
    case PlyType::kInt16: case PlyType::kUint16: return 2;
    case PlyType::kInt32: case PlyType::kUint32: case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
  PlyType type = PlyType::kFloat32;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

// Reads one value of a PLY property from a binary or ASCII stream.
class PlyValueReader {
 public:
  PlyValueReader(std::istream& in, bool ascii, bool big_endian, const std::string& path)
      : in_(in), ascii_(ascii), big_endian_(big_endian), path_(path) {}

  double Read(PlyType type) {
    if (ascii_) {
      double v;
      if (!(in_ >> v)) throw InputError::At(path_, "body", "truncated or malformed ASCII data");
      return v;
    }
    unsigned char bytes[8];
    const int size = PlyTypeSize(type);
    if (!in_.read(reinterpret_cast<char*>(bytes), size)) throw InputError::At(path_, "body", "truncated binary data");
    if (big_endian_) std::reverse(bytes, bytes + size);
    switch (type) {
      case PlyType::kInt8: { std::int8_t v; std::memcpy(&v, bytes, 1); return v; }
      case PlyType::kUint8: return bytes[0];
      case PlyType::kInt16: { std::int16_t v; std::memcpy(&v, bytes, 2); return v; }
      case PlyType::kUint16: { std::uint16_t v; std::memcpy(&v, bytes, 2); return v; }
      case PlyType::kInt32: { std::int32_t v; std::memcpy(&v, bytes, 4); return v; }
      case PlyType::kUint32: { std::uint32_t v; std::memcpy(&v, bytes, 4); return v; }
      case PlyType::kFloat32: { float v; std::memcpy(&v, bytes, 4); return v; }
      case PlyType::kFloat64: { double v; std::memcpy(&v, bytes, 8); return v; }
    }
    return 0;
  }

 private:
  std::istream& in_;
  bool ascii_, big_endian_;
  const std::string& path_;
};


struct PlyHeader {
  bool ascii = false, big_endian = false;
  std::vector<PlyElement> elements;
  std::vector<std::string> comments;
};

// Reads the header up to end_header; `in` is left at the body.
PlyHeader ReadPlyHeader(std::istream& in, const std::string& path) {
  std::string line;
  std::getline(in, line);
  if (line.rfind("ply", 0) != 0) throw InputError::At(path, "header", "not a PLY file (no \"ply\" magic)");
  PlyHeader h;
  bool have_format = false;
  std::vector<PlyElement>& elements = h.elements;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "end_header") break;
    if (keyword == "comment") {
      h.comments.push_back(line.size() > 8 ? line.substr(8) : std::string());
      continue;
    }
    if (keyword == "obj_info" || keyword.empty()) continue;
    if (keyword == "format") {
      std::string format;
      words >> format;
      if (format == "ascii") h.ascii = true;
      else if (format == "binary_big_endian") h.big_endian = true;
      else if (format != "binary_little_endian") throw InputError::At(path, "header", "unknown format " + format);
      have_format = true;
    } else if (keyword == "element") {
      PlyElement e;
      long long count = -1;
      words >> e.name >> count;
      if (count < 0 || count > (1LL << 31)) throw InputError::At(path, "header", "bad count for element " + e.name);
      e.count = std::size_t(count);
      elements.push_back(e);
    } else if (keyword == "property") {
      if (elements.empty()) throw InputError::At(path, "header", "property before any element");
      PlyProperty p;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type >> p.name;
        p.is_list = true;
        if (!ParsePlyType(count_type, &p.count_type) || !ParsePlyType(item_type, &p.type)) {
          throw InputError::At(path, "header", "unknown list type in property " + p.name);
        }
      } else {
        words >> p.name;
        if (!ParsePlyType(type, &p.type)) throw InputError::At(path, "header", "unknown type " + type + " of property " + p.name);
      }
      elements.back().properties.push_back(p);
    } else {
      throw InputError::At(path, "header", "unknown header line \"" + line + "\"");
    }
  }
  if (!have_format) throw InputError::At(path, "header", "no format line");
  return h;
}

// Skips one element's items.
void SkipElement(const PlyElement& e, PlyValueReader& reader) {
  for (std::size_t item = 0; item < e.count; ++item) {
    for (const PlyProperty& p : e.properties) {
      if (p.is_list) {
        const int n = int(reader.Read(p.count_type));
        for (int k = 0; k < n; ++k) reader.Read(p.type);
      } else {
        reader.Read(p.type);
      }
    }
  }
}

}  // namespace

TriangleMesh ReadPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError::At(path, "", "cannot open for reading");
  const PlyHeader header = ReadPlyHeader(in, path);
  const std::vector<PlyElement>& elements = header.elements;
  TriangleMesh mesh;
  PlyValueReader reader(in, header.ascii, header.big_endian, path);
  for (const PlyElement& e : elements) {
    if (e.name == "vertex") {
      int ix = -1, iy = -1, iz = -1, ilabel = -1, izone = -1, icurves = -1, isupport = -1;
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        if (e.properties[i].name == "x") ix = int(i);
        if (e.properties[i].name == "y") iy = int(i);
        if (e.properties[i].name == "z") iz = int(i);
        if (e.properties[i].name == "label") ilabel = int(i);
        if (e.properties[i].name == "zone") izone = int(i);
        if (e.properties[i].name == "curves") icurves = int(i);
        if (e.properties[i].name == "support") isupport = int(i);
      }
      if (ix < 0 || iy < 0 || iz < 0) throw InputError::At(path, "header", "element vertex lacks x, y or z");
      mesh.vertices.reserve(e.count);
      std::vector<double> values(e.properties.size());
      for (std::size_t v = 0; v < e.count; ++v) {
        for (std::size_t i = 0; i < e.properties.size(); ++i) {
          const PlyProperty& p = e.properties[i];
          if (p.is_list) {
            const int n = int(reader.Read(p.count_type));
            for (int k = 0; k < n; ++k) reader.Read(p.type);
            values[i] = 0;
          } else {
            values[i] = reader.Read(p.type);
          }
        }
        const Eigen::Vector3d position(values[std::size_t(ix)], values[std::size_t(iy)], values[std::size_t(iz)]);
        if (!position.allFinite()) throw InputError::At(path, "vertex " + std::to_string(v), "non-finite coordinate");
        mesh.vertices.push_back(position);
        if (ilabel >= 0) mesh.vertex_labels.push_back(std::int32_t(values[std::size_t(ilabel)]));
        if (izone >= 0) mesh.vertex_zones.push_back(std::uint8_t(values[std::size_t(izone)]));
        if (icurves >= 0) mesh.vertex_curves.push_back(std::uint32_t(values[std::size_t(icurves)]));
        if (isupport >= 0) mesh.vertex_support.push_back(std::uint8_t(values[std::size_t(isupport)]));
      }
    } else if (e.name == "face") {
      int index_property = -1;
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        if (e.properties[i].is_list && (e.properties[i].name == "vertex_indices" || e.properties[i].name == "vertex_index")) {
          index_property = int(i);
        }
      }
      if (index_property < 0) throw InputError::At(path, "header", "element face lacks a vertex_indices list");
      mesh.faces.reserve(e.count);
      std::vector<int> polygon;
      for (std::size_t f = 0; f < e.count; ++f) {
        for (std::size_t i = 0; i < e.properties.size(); ++i) {
          const PlyProperty& p = e.properties[i];
          if (!p.is_list) {
            reader.Read(p.type);
            continue;
          }
          const int n = int(reader.Read(p.count_type));
          if (n < 0 || n > 1000) throw InputError::At(path, "face " + std::to_string(f), "bad vertex count");
          polygon.clear();
          for (int k = 0; k < n; ++k) {
            const double index = reader.Read(p.type);
            polygon.push_back(int(index));
          }
          if (int(i) != index_property) continue;
          if (n < 3) throw InputError::At(path, "face " + std::to_string(f), "fewer than 3 vertices");
          for (int index : polygon) {
            if (index < 0 || std::size_t(index) >= mesh.vertices.size()) {
              throw InputError::At(path, "face " + std::to_string(f), "vertex index " + std::to_string(index) + " out of range");
            }
          }
          AddPolygon(&mesh, polygon);
        }
      }
    } else {
      SkipElement(e, reader);  // other elements
    }
  }
  if (!mesh.vertex_labels.empty() && mesh.vertex_labels.size() != mesh.vertices.size()) mesh.vertex_labels.clear();
  if (!mesh.vertex_zones.empty() && mesh.vertex_zones.size() != mesh.vertices.size()) mesh.vertex_zones.clear();
  if (!mesh.vertex_curves.empty() && mesh.vertex_curves.size() != mesh.vertices.size()) mesh.vertex_curves.clear();
  if (!mesh.vertex_support.empty() && mesh.vertex_support.size() != mesh.vertices.size()) mesh.vertex_support.clear();
  return mesh;
}

TriangleMesh ReadObj(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError::At(path, "", "cannot open for reading");
  TriangleMesh mesh;
  std::string line;
  int line_number = 0;
  std::vector<int> polygon;
  while (std::getline(in, line)) {
    ++line_number;
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "v") {
      double x, y, z;
      if (!(words >> x >> y >> z)) throw InputError::At(path, "line " + std::to_string(line_number), "malformed vertex");
      mesh.vertices.emplace_back(x, y, z);
    } else if (keyword == "f") {
      polygon.clear();
      std::string item;
      while (words >> item) {
        const long index = std::strtol(item.c_str(), nullptr, 10);
        // OBJ indices are 1-based; negative ones count back from the last vertex.
        const long resolved = index > 0 ? index - 1 : long(mesh.vertices.size()) + index;
        if (index == 0 || resolved < 0 || resolved >= long(mesh.vertices.size())) {
          throw InputError::At(path, "line " + std::to_string(line_number), "face index " + item + " out of range");
        }
        polygon.push_back(int(resolved));
      }
      if (polygon.size() < 3) throw InputError::At(path, "line " + std::to_string(line_number), "face with fewer than 3 vertices");
      AddPolygon(&mesh, polygon);
    }
  }
  return mesh;
}

TriangleMesh ReadMesh(const std::string& path) {
  const std::string lower = Lower(path);
  auto ends_with = [&](const std::string& suffix) {
    return lower.size() >= suffix.size() && lower.compare(lower.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (ends_with(".ply")) return ReadPly(path);
  if (ends_with(".obj")) return ReadObj(path);
  throw InputError::At(path, "", "unknown mesh format (expected .ply or .obj)");
}

void WritePly(const std::string& path, const TriangleMesh& mesh, const PlyWriteOptions& options) {
  const bool labels = options.write_labels && mesh.vertex_labels.size() == mesh.vertices.size() && !mesh.vertices.empty();
  const bool zones = options.write_labels && mesh.vertex_zones.size() == mesh.vertices.size() && !mesh.vertices.empty();
  const bool curves = options.write_labels && mesh.vertex_curves.size() == mesh.vertices.size() && !mesh.vertices.empty();
  const bool support = options.write_labels && mesh.vertex_support.size() == mesh.vertices.size() && !mesh.vertices.empty();
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\n";
  if (!options.comment.empty()) {
    std::string comment = options.comment;
    std::replace(comment.begin(), comment.end(), '\n', ' ');
    header << "comment " << comment << "\n";
  }
  header << "element vertex " << mesh.vertices.size() << "\n"
         << "property double x\nproperty double y\nproperty double z\n";
  if (labels) header << "property int label\n";
  if (zones) header << "property uchar zone\n";
  if (curves) header << "property uint curves\n";
  if (support) header << "property uchar support\n";
  header << "element face " << mesh.faces.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::string bytes = header.str();
  const std::size_t vertex_size = 24 + (labels ? 4 : 0) + (zones ? 1 : 0) + (curves ? 4 : 0) + (support ? 1 : 0);
  bytes.reserve(bytes.size() + mesh.vertices.size() * vertex_size + mesh.faces.size() * 13);
  auto append = [&bytes](const void* data, std::size_t size) {
    bytes.append(static_cast<const char*>(data), size);  // x86-64 and ARM Linux are little-endian
  };
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    append(mesh.vertices[v].data(), 24);
    if (labels) append(&mesh.vertex_labels[v], 4);
    if (zones) append(&mesh.vertex_zones[v], 1);
    if (curves) append(&mesh.vertex_curves[v], 4);
    if (support) append(&mesh.vertex_support[v], 1);
  }
  for (const auto& f : mesh.faces) {
    const std::uint8_t three = 3;
    append(&three, 1);
    const std::int32_t indices[3] = {f[0], f[1], f[2]};
    append(indices, 12);
  }
  WriteFileAtomically(path, bytes);
}


void PointCloud::Reserve(std::size_t n) {
  positions.reserve(n);
  normals.reserve(n);
  colors.reserve(n);
  views.reserve(n);
  quality.reserve(n);
}

void PointCloud::Add(const Eigen::Vector3f& position, const Eigen::Vector3f& normal,
                     const std::array<std::uint8_t, 3>& color, std::uint8_t view, float quality_value) {
  positions.push_back(position);
  normals.push_back(normal);
  colors.push_back(color);
  views.push_back(view);
  quality.push_back(quality_value);
}

std::string PointCloud::Validate() const {
  const std::size_t n = positions.size();
  if (!normals.empty() && normals.size() != n) return "normals and positions differ in count";
  if (!colors.empty() && colors.size() != n) return "colours and positions differ in count";
  if (!views.empty() && views.size() != n) return "views and positions differ in count";
  if (!quality.empty() && quality.size() != n) return "quality and positions differ in count";
  for (std::size_t i = 0; i < n; ++i) {
    if (!positions[i].allFinite()) return "point " + std::to_string(i) + " is not finite";
  }
  return "";
}

void WriteCloudPly(const std::string& path, const PointCloud& cloud, const std::string& comment) {
  const std::string why = cloud.Validate();
  if (!why.empty()) throw InternalError(path + ": " + why);
  std::string header = "ply\nformat binary_little_endian 1.0\n";
  if (!comment.empty()) header += "comment " + comment + "\n";
  header += "element vertex " + std::to_string(cloud.size()) + "\nproperty float x\nproperty float y\nproperty float z\n";
  if (!cloud.normals.empty()) header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (!cloud.colors.empty()) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (!cloud.views.empty()) header += "property uchar view\n";
  if (!cloud.quality.empty()) header += "property float quality\n";
  header += "end_header\n";
  const std::size_t stride = 12 + (cloud.normals.empty() ? 0 : 12) + (cloud.colors.empty() ? 0 : 3) +
                             (cloud.views.empty() ? 0 : 1) + (cloud.quality.empty() ? 0 : 4);
  std::string body(stride * cloud.size(), '\0');
  char* out = body.data();
  const auto put = [&out](const void* data, std::size_t size) {
    std::memcpy(out, data, size);  // the project builds for little-endian machines (format/cloud.md)
    out += size;
  };
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    put(cloud.positions[i].data(), 12);
    if (!cloud.normals.empty()) put(cloud.normals[i].data(), 12);
    if (!cloud.colors.empty()) put(cloud.colors[i].data(), 3);
    if (!cloud.views.empty()) put(&cloud.views[i], 1);
    if (!cloud.quality.empty()) put(&cloud.quality[i], 4);
  }
  WriteFileAtomically(path, header + body);
}

std::vector<std::string> ReadPlyComments(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError::At(path, "", "cannot open for reading");
  return ReadPlyHeader(in, path).comments;
}

PointCloud ReadCloudPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError::At(path, "", "cannot open for reading");
  const PlyHeader header = ReadPlyHeader(in, path);
  PlyValueReader reader(in, header.ascii, header.big_endian, path);
  PointCloud cloud;
  bool seen_vertex = false;
  for (const PlyElement& e : header.elements) {
    if (e.name != "vertex" || seen_vertex) {
      SkipElement(e, reader);
      continue;
    }
    seen_vertex = true;
    const auto find = [&e](const char* name) {
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        if (e.properties[i].name == name && !e.properties[i].is_list) return int(i);
      }
      return -1;
    };
    const int x = find("x"), y = find("y"), z = find("z"), nx = find("nx"), ny = find("ny"), nz = find("nz");
    const int red = find("red"), green = find("green"), blue = find("blue"), view = find("view"), q = find("quality");
    if (x < 0 || y < 0 || z < 0) throw InputError::At(path, "header", "element vertex lacks x, y or z");
    const bool normals = nx >= 0 && ny >= 0 && nz >= 0, colors = red >= 0 && green >= 0 && blue >= 0;
    cloud.positions.reserve(e.count);
    std::vector<double> v(e.properties.size());
    for (std::size_t k = 0; k < e.count; ++k) {
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        const PlyProperty& p = e.properties[i];
        if (p.is_list) {
          const int n = int(reader.Read(p.count_type));
          for (int j = 0; j < n; ++j) reader.Read(p.type);
          v[i] = 0;
        } else {
          v[i] = reader.Read(p.type);
        }
      }
      const auto at = [&v](int i) { return v[std::size_t(i)]; };
      const Eigen::Vector3f position(float(at(x)), float(at(y)), float(at(z)));
      if (!position.allFinite()) throw InputError::At(path, "vertex " + std::to_string(k), "non-finite coordinate");
      cloud.positions.push_back(position);
      if (normals) cloud.normals.emplace_back(float(at(nx)), float(at(ny)), float(at(nz)));
      if (colors) {
        cloud.colors.push_back({std::uint8_t(at(red)), std::uint8_t(at(green)), std::uint8_t(at(blue))});
      }
      if (view >= 0) cloud.views.push_back(std::uint8_t(at(view)));
      if (q >= 0) cloud.quality.push_back(float(at(q)));
    }
  }
  if (!seen_vertex) throw InputError::At(path, "header", "no vertex element");
  return cloud;
}

}  // namespace polescan
