// Writes sample range bundles (src/polescan/bundle/range_sample.h) for the
// format-conformance tests that read them without polescan:
//   write_range_samples OUT_DIR RIGS_DIR
// OUT_DIR/range-tiny2.h5        tiny2 as the rig describes it (v coded, 8-bit RGB texture)
// OUT_DIR/range-tiny2-mixed.h5  B1 codes v then u, 12-bit camera, grey texture
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "polescan/bundle/range_bundle.h"
#include "polescan/bundle/range_sample.h"

int main(int argc, char** argv) {
  using namespace polescan;
  if (argc != 3) {
    std::fprintf(stderr, "usage: write_range_samples OUT_DIR RIGS_DIR\n");
    return 2;
  }
  try {
    const std::filesystem::path out(argv[1]);
    std::filesystem::create_directories(out);
    CaptureHeader header;
    header.created_utc = "2026-01-01T00:00:00Z";
    header.writer = "write_range_samples";
    header.subject_id = "sample";
    header.session_id = "samples";
    Provenance provenance;
    provenance.tool = "write_range_samples";
    provenance.version = kRangeFormatVersion;
    CaptureMetadata capture = MakeCaptureMetadata(LoadRig(std::string(argv[2]) + "/tiny2.json"), header, provenance);
    for (const char* name : {"range-tiny2.h5", "range-tiny2-mixed.h5"}) {
      std::filesystem::remove(out / name);
    }
    WriteRangeBundle((out / "range-tiny2.h5").string(), MakeSampleRangeBundle(capture));

    RangefinderCapture& b = capture.rangefinders[1];
    b.projector.coded_axes = CodedAxes::kUV;
    b.sequence.axes = {AxisCoding{PatternAxis::kV, 6, 1.0, 0.0}, AxisCoding{PatternAxis::kU, 6, 1.0, 0.0}};
    b.bit_depth = 12;
    b.texture_channels = 1;
    WriteRangeBundle((out / "range-tiny2-mixed.h5").string(), MakeSampleRangeBundle(capture));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "write_range_samples: %s\n", e.what());
    return 1;
  }
  return 0;
}
