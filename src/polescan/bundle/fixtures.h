// The generator of format/fixtures/: small valid bundles and one invalid
// bundle per kind of violation, each with the HDF5 path and message a reader
// must report. Fixtures are made by this code, never edited by hand; a test
// regenerates them and compares the bytes with the committed files.
#pragma once

#include <string>
#include <vector>

namespace polescan {

struct FixtureRecord {
  std::string file;              // relative to the fixture folder: "valid/x.h5", "invalid/y.h5"
  bool valid = true;
  std::string expected_path;     // invalid only: the HDF5 path the violation names
  std::string expected_message;  // invalid only: a fragment of its message
  std::string description;       // what the fixture is
};

// Writes every fixture under `folder` (valid/, invalid/ and fixtures.json,
// the manifest of records) from the tiny rig description at `rig_path`.
std::vector<FixtureRecord> WriteFormatFixtures(const std::string& rig_path, const std::string& folder);

// Flips one byte in the middle of chunk `chunk_index` (in HDF5's chunk
// order) of a dataset, on disk: a stored chunk whose checksum fails.
void FlipByteInChunk(const std::string& path, const std::string& dataset_path, int chunk_index);

}  // namespace polescan
