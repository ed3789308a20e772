// Internal to the bundle module: names of groups, and the semantic checks of
// metadata shared by the writer and the reader.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/util/error.h"

namespace polescan {

constexpr const char* kRigGroup = "/rig";
constexpr const char* kPolesGroup = "/rig/poles";
constexpr const char* kRangefindersGroup = "/rangefinders";
constexpr const char* kProvenanceGroup = "/provenance";
constexpr const char* kCameraModelName = "pinhole-brown-conrady";

std::string RangefinderPath(const std::string& id);

// Receives violations: collects them, or throws on the first.
class ViolationSink {
 public:
  // strict: Fail() throws InputError "<file>: <path>: <message>".
  ViolationSink(std::string file, bool strict) : file_(std::move(file)), strict_(strict) {}
  void Fail(const std::string& path, const std::string& message) {
    if (strict_) throw InputError::At(file_, path, message);
    violations_.push_back({path, message});
  }
  const std::vector<Violation>& violations() const { return violations_; }
  bool ok() const { return violations_.empty(); }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  bool strict_;
  std::vector<Violation> violations_;
};

// Rules both bundles share. /rangefinders holds 1 .. kMaxRangefinders of them:
void CheckRangefinderCount(std::size_t count, ViolationSink& sink);
// a rangefinder id is non-empty, without '/', not "." and not in `ids` (it
// is added); false, reported, otherwise.
bool CheckRangefinderId(const std::string& id, std::set<std::string>* ids, ViolationSink& sink);
// a transform is rigid (Rigid3d::FromMatrix accepts it).
bool IsRigid(const Rigid3d& transform);

// Semantic checks of parsed or to-be-written metadata (ids, ranges, the
// sequence, timestamps, rigid transforms, limits).
void CheckMetadataSemantics(const CaptureMetadata& metadata, ViolationSink& sink);

}  // namespace polescan
