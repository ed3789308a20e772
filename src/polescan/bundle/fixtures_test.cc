// The committed format fixtures: every valid one is accepted, every invalid
// one is refused with its specific HDF5 path and message, and the generator
// still produces the committed bytes.
#include "polescan/bundle/fixtures.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/bundle/range_bundle.h"
#include "polescan/bundle/truth_bundle.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"
#include "polescan/util/sha256.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;
const fs::path kFixtures = fs::path(POLESCAN_SOURCE_DIR) / "format" / "fixtures";

std::vector<FixtureRecord> CommittedRecords() {
  std::vector<FixtureRecord> records;
  const JsonDocument doc = JsonDocument::Load((kFixtures / "fixtures.json").string());
  for (const JsonField& f : doc.root().Items()) {
    FixtureRecord r;
    r.file = f["file"].String();
    r.valid = f["valid"].Bool();
    if (!r.valid) {
      r.expected_path = f["expected_path"].String();
      r.expected_message = f["expected_message"].String();
    }
    records.push_back(r);
  }
  return records;
}

TEST(Fixtures, ValidAcceptedInvalidRefusedWithTheirMessages) {
  const std::vector<FixtureRecord> records = CommittedRecords();
  ASSERT_GE(records.size(), 25u);
  for (const FixtureRecord& r : records) {
    const std::string path = (kFixtures / r.file).string();
    const std::vector<Violation> violations = ValidateCaptureBundle(path);
    if (r.valid) {
      EXPECT_TRUE(violations.empty()) << r.file << ": " << (violations.empty() ? "" : violations[0].ToString());
      EXPECT_NO_THROW(CaptureReader reader(path)) << r.file;
      continue;
    }
    ASSERT_FALSE(violations.empty()) << r.file << " was accepted";
    bool found = false;
    for (const Violation& v : violations) {
      found |= v.path == r.expected_path && v.message.find(r.expected_message) != std::string::npos;
    }
    EXPECT_TRUE(found) << r.file << ": expected " << r.expected_path << ": ..." << r.expected_message
                       << "..., got " << violations[0].ToString();
    // The reader refuses it too: at open, or, for damaged pixel data, when the pixels are read.
    try {
      CaptureReader reader(path);
      for (int rf = 0; rf < reader.num_rangefinders(); ++rf) reader.ReadStack<std::uint16_t>(rf);
      ADD_FAILURE() << r.file << ": the reader accepted it";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
      EXPECT_NE(message.find(r.expected_path), std::string::npos) << message;
    }
  }
}

TEST(Fixtures, GeneratorReproducesTheCommittedBytes) {
  const fs::path out = fs::path(::testing::TempDir()) / "regenerated_fixtures";
  fs::remove_all(out);
  const std::vector<FixtureRecord> generated =
      WriteFormatFixtures(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/tiny2.json", out.string());
  const std::vector<FixtureRecord> committed = CommittedRecords();
  ASSERT_EQ(generated.size(), committed.size());
  for (const FixtureRecord& r : generated) {
    EXPECT_EQ(Sha256OfFile((out / r.file).string()), Sha256OfFile((kFixtures / r.file).string()))
        << r.file << " differs from the committed fixture: run polescan-make-fixtures and review the change";
  }
  EXPECT_EQ(Sha256OfFile((out / "fixtures.json").string()), Sha256OfFile((kFixtures / "fixtures.json").string()));
}


// Files of the format versions before fixed-length strings (format/fixtures/legacy/,
// frozen: written by the writers of then) still read, and say what today's files say.
TEST(Fixtures, LegacyVariableLengthStringFilesStillRead) {
  const fs::path legacy = kFixtures / "legacy";
  const std::string old_capture = (legacy / "capture-1.0.0-tiny2-uint8.h5").string();
  EXPECT_TRUE(ValidateCaptureBundle(old_capture).empty());
  const CaptureReader old_reader(old_capture), new_reader((kFixtures / "valid" / "tiny2-uint8.h5").string());
  const CaptureMetadata& a = old_reader.metadata();
  const CaptureMetadata& b = new_reader.metadata();
  EXPECT_EQ(a.header.format_version, "1.0.0");
  EXPECT_EQ(b.header.format_version, kCaptureFormatVersion);
  EXPECT_EQ(a.header.subject_id, b.header.subject_id);
  EXPECT_EQ(a.header.writer, b.header.writer);
  EXPECT_EQ(a.rig_description_json, b.rig_description_json);
  EXPECT_EQ(a.provenance.options, b.provenance.options);
  EXPECT_EQ(a.provenance.tool, b.provenance.tool);
  ASSERT_EQ(a.rangefinders.size(), b.rangefinders.size());
  for (std::size_t r = 0; r < a.rangefinders.size(); ++r) {
    EXPECT_EQ(a.rangefinders[r].id, b.rangefinders[r].id);
    EXPECT_EQ(a.rangefinders[r].pole, b.rangefinders[r].pole);
    ASSERT_EQ(a.rangefinders[r].num_frames(), b.rangefinders[r].num_frames());
    EXPECT_EQ(old_reader.ReadStack<std::uint16_t>(int(r)), new_reader.ReadStack<std::uint16_t>(int(r)));
  }

  const std::string old_range = (legacy / "range-1.1.0-tiny2-uint8.h5").string();
  EXPECT_TRUE(ValidateRangeBundle(old_range).empty());
  const RangeBundle range = ReadRangeBundle(old_range);
  EXPECT_EQ(range.format_version, "1.1.0");
  EXPECT_EQ(range.subject_id, a.header.subject_id);
  ASSERT_EQ(range.rangefinders.size(), a.rangefinders.size());
  EXPECT_EQ(range.rangefinders[0].id, a.rangefinders[0].id);

  const std::vector<RangefinderTruth> truth = ReadRangeTruth((legacy / "truth-1.0.0-tiny2-cylinder.h5").string());
  ASSERT_EQ(truth.size(), a.rangefinders.size());
  EXPECT_EQ(truth[0].id, a.rangefinders[0].id);
}

}  // namespace
}  // namespace polescan
