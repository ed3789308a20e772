// The study's results (format/study.md), gathered from every subject's work
// folder in subject order, never in the order subjects finished:
//   results/measurements.csv  a row per subject, a column per measurement (mm)
//   results/summary.json      counts, each failure in one line, per-stage times and peak memory
//   results/iso20685.json/.md where truth exists: per measurement N, mean error, SD,
//                             95 % confidence interval of the mean, allowable error, verdict
// Each file is rewritten only when its content changes.
#pragma once

#include <string>
#include <vector>

namespace polescan::farm {

struct StudyFailure {
  std::string capture;  // "captures/S0003.h5"
  std::string stage;    // "decode", "calibrate", "plan" (the capture could not be read)
  std::string line;
};

struct StudyResults {
  int captures = 0;
  int subjects = 0;
  int completed = 0;   // subjects with measurements
  int incomplete = 0;  // subjects neither measured nor failed (make was stopped)
  std::vector<StudyFailure> failures;
};

// Gathers and writes the results of the study in the current directory.
StudyResults WriteStudyResults();

}  // namespace polescan::farm
