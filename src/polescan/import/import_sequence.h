// The sequence description of an image folder (format/import.md): what each
// image shows, the projector's size, and optionally the image files in frame
// order. Either a preset,
//   {"preset": "opencv-graycode", "projector_width": 1024, "projector_height": 768}
// or the rig-sequence object of format/rig.md (generator or explicit frames)
// with the projector size beside it:
//   {"projector_width": 1024, "projector_height": 768, "generator": "gray-code",
//    "axes": [{"axis": "u", "code_bits": 10}], "white_black": "first"}
#pragma once

#include <string>
#include <vector>

#include "polescan/rig/sequence.h"
#include "polescan/util/json.h"

namespace polescan {

struct ImportSequence {
  PatternSequence sequence;
  int projector_width = 0;   // projector pixels
  int projector_height = 0;  // projector pixels
  std::string preset;        // "opencv-graycode", or "" for the general form
  // The image files in frame order, relative to the image folder; empty when
  // the description does not list them (the folder's files are then taken in
  // natural order).
  std::vector<std::string> images;
};

// Errors name the file and the field ("seq.json: axes[0].code_bits: ...").
ImportSequence ParseImportSequence(const JsonDocument& document);
ImportSequence LoadImportSequence(const std::string& path);

}  // namespace polescan
