#include "polescan/import/import_sequence.h"

#include <fmt/format.h>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/util/error.h"

namespace polescan {

namespace {

// The members of an import description that are not part of the rig sequence.
const char* const kImportKeys[] = {"preset", "projector_width", "projector_height", "images", "comment"};

}  // namespace

ImportSequence ParseImportSequence(const JsonDocument& document) {
  const JsonField root = document.root();
  if (!root.IsObject()) root.Fail("expected a JSON object");
  ImportSequence s;
  s.projector_width = int(root["projector_width"].IntegerIn(1, kMaxImageSide));
  s.projector_height = int(root["projector_height"].IntegerIn(1, kMaxImageSide));
  if (auto comment = root.Optional("comment")) comment->String();
  if (auto images = root.Optional("images")) {
    for (const JsonField& image : images->Items()) {
      std::string name = image.String();
      if (name.empty()) image.Fail("an empty file name");
      s.images.push_back(std::move(name));
    }
    if (s.images.empty()) images->Fail("an empty list (leave it out to take the folder's images in natural order)");
  }
  if (auto preset = root.Optional("preset")) {
    root.RejectUnknownKeys({"preset", "projector_width", "projector_height", "images", "comment"});
    s.preset = preset->OneOf({"opencv-graycode"});
    s.sequence = MakeOpenCvGrayCodeSequence(s.projector_width, s.projector_height);
  } else {
    // The general form: everything else is the rig-sequence object of format/rig.md.
    // Its copy keeps the field paths, so errors still name the document's fields.
    nlohmann::json rest = document.json();
    for (const char* key : kImportKeys) rest.erase(key);
    if (!rest.contains("axes")) {
      root.Fail("give a \"preset\" or a sequence: \"axes\" with a \"generator\" or \"frames\" (format/import.md)");
    }
    s.sequence = ParsePatternSequence(JsonField(&rest, root.file(), ""));
  }
  if (!s.images.empty() && s.images.size() != std::size_t(s.sequence.num_frames())) {
    root["images"].Fail(std::to_string(s.images.size()) + " files listed, the sequence has " +
                        std::to_string(s.sequence.num_frames()) + " frames");
  }
  // Stripe 0 must begin on the projector: an offset beyond it codes nothing.
  for (const AxisCoding& axis : s.sequence.axes) {
    const int size = axis.axis == PatternAxis::kU ? s.projector_width : s.projector_height;
    const double end = axis.offset_px + double(1L << axis.code_bits) * axis.stripe_width_px;
    if (axis.offset_px >= size - 0.5 || end <= -0.5) {
      root.Fail(fmt::format("axis {}: the stripes (projector coordinates {:g} .. {:g}) miss the projector's {} pixels",
                            ToString(axis.axis), axis.offset_px - 0.5, end - 0.5, size));
    }
  }
  return s;
}

ImportSequence LoadImportSequence(const std::string& path) { return ParseImportSequence(JsonDocument::Load(path)); }

}  // namespace polescan
