// polescan-make-fixtures: the generator of format/fixtures/ and of test-card
// bundles (a rig's pattern sequences on a flat screen, for examples and I/O tests).
#include <iostream>

#include "polescan/bundle/bundle_options_json.h"
#include "polescan/bundle/capture_bundle.h"
#include "polescan/bundle/fixtures.h"
#include "polescan/bundle/test_card.h"
#include "polescan/rig/rig.h"
#include "polescan/util/error.h"
#include "polescan/util/time.h"
#include "polescan/util/version.h"
#include "tools/common/cli.h"

int main(int argc, char** argv) {
  polescan::cli::Tool tool("make-fixtures", "Write the format fixtures, or a test-card capture bundle for a rig.");
  CLI::App& app = tool.app();
  app.require_subcommand(1);
  // The common options (--threads, --summary, ...) may follow the subcommand's.
  app.fallthrough();

  std::string fixture_rig, fixture_out;
  CLI::App* format = app.add_subcommand("format", "Write valid/ and invalid/ fixtures and fixtures.json into a folder");
  format->add_option("--rig", fixture_rig, "the tiny rig description (datasets/rigs/tiny2.json)")->required();
  format->add_option("--out", fixture_out, "output folder (format/fixtures)")->required();

  std::string card_rig, card_out, subject_id = "test-card", session_id = "example", created_utc;
  double distance_mm = 1000;
  int deflate_level = 1;
  CLI::App* card = app.add_subcommand("test-card", "Write a capture bundle of each rangefinder's patterns on a flat screen");
  card->add_option("--rig", card_rig, "rig description")->required();
  card->add_option("--out", card_out, "output capture bundle (.h5)")->required();
  card->add_option("--distance-mm", distance_mm, "screen distance along each camera's axis, mm")->check(CLI::Range(10.0, 1e5));
  card->add_option("--subject-id", subject_id, "subject_id to record");
  card->add_option("--session-id", session_id, "session_id to record");
  card->add_option("--created-utc", created_utc, "creation time to record (default: now)");
  card->add_option("--deflate", deflate_level, "deflate level 0..9")->check(CLI::Range(0, 9));

  return tool.Run(argc, argv, [&] {
    using namespace polescan;
    if (format->parsed()) {
      const auto records = WriteFormatFixtures(fixture_rig, fixture_out);
      std::cout << "wrote " << records.size() << " fixtures and fixtures.json to " << fixture_out << "\n";
      tool.summary().AddInput("rig", fixture_rig);
      tool.summary().AddOutput("fixtures", fixture_out);
      tool.summary().figures() = {{"fixtures", records.size()}};
      return 0;
    }
    const Rig rig = LoadRig(card_rig);
    CaptureHeader header;
    header.created_utc = created_utc.empty() ? UtcNowIso8601() : created_utc;
    Require(IsUtcIso8601(header.created_utc), "--created-utc: \"" + created_utc + "\" is not ISO 8601 UTC");
    header.writer = VersionLine("make-fixtures");
    header.subject_id = subject_id;
    header.session_id = session_id;
    CaptureWriterOptions writer_options;
    writer_options.deflate_level = deflate_level;
    TestCardOptions options;
    options.distance_mm = distance_mm;
    Provenance provenance = Provenance::ForTool("polescan-make-fixtures");
    provenance.options = {{"scene", "test-card"}, {"test_card", ToJson(options)}, {"writer", ToJson(writer_options)}};
    provenance.AddInput("rig", card_rig);
    const CaptureMetadata metadata = MakeCaptureMetadata(rig, header, provenance);
    WriteTestCardBundle(card_out, metadata, writer_options, options);
    std::cout << "wrote " << card_out << "\n";
    tool.summary().RecordProvenance(provenance);
    tool.summary().AddOutput("capture", card_out);
    tool.summary().figures() = {{"rangefinders", rig.rangefinders.size()}};
    return 0;
  });
}
