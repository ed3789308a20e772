// Parameters of a generated body: sex, anthropometric dimensions (mm) and pose.
//
//   BodyParameters median = MedianBody(Sex::kFemale);
//   BodyParameters someone = SampleBody(Sex::kMale, /*seed=*/7, /*index=*/12);
//   BodyParameters custom = ParseBodyParameters(JsonDocument::Load("PARAMS.json"));
//
// Dimensions are keyed by snake_case names. Nine are *targets*, the
// measurements the generator must reproduce (TargetKeys(), nine of the
// BodyMeasurementKeys() of measure/body_measurements.h, with their
// definitions); the others are *drivers*, ANSUR II variables that shape the
// rest of the body (heights of landmarks, breadths and depths, limb girths,
// head, hands and feet). Some drivers share their key with a measurement the
// generator only measures (cervicale_height, waist_height, calf_girth,
// ankle_girth, wrist_girth): the driver is the ANSUR II value that
// measurement reproduces, to within how the shape is built. Every
// dimension except arm_length is one ANSUR II variable (DimensionAnsurName);
// arm_length is acromionradialelength + radialestylionlength, and the drivers
// upper_arm_length and forearm_length only set how it divides.
//
// Statistics: BodyDistribution is the multivariate normal of all ANSUR II
// variables of one sex (means, SDs, correlations from ansur2_statistics.h).
// Values left unspecified are its conditional mean given the specified ones.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "polescan/measure/sex.h"
#include "polescan/util/json.h"
#include "polescan/util/random.h"

namespace polescan {

// The shape drivers as typed keys, in DriverKeys() order (a test checks that
// the two agree), so that the generator names a dimension by an identifier
// the compiler checks instead of by a string.
enum class Driver {
  kUpperArmLength, kForearmLength, kChestHeight, kWaistHeight, kButtockHeight, kAcromionHeight, kCervicaleHeight,
  kAxillaHeight, kSuprasternaleHeight, kTenthRibHeight, kTrochanterHeight, kKneeHeight, kAnkleHeight,
  kChestBreadth, kChestDepth, kWaistBreadth, kWaistDepth, kHipBreadth, kButtockDepth, kBideltoidBreadth,
  kNeckBaseGirth, kHeadGirth, kHeadBreadth, kHeadLength, kTragionTopOfHead, kMentonSellionLength,
  kBicepsGirthFlexed, kForearmGirthFlexed, kWristGirth, kLowerThighGirth, kCalfGirth, kAnkleGirth, kHandLength,
  kHandBreadth, kPalmLength, kFootLength, kFootBreadth, kHeelBreadth,
};
// The driver's key in dimensions_mm ("waist_depth").
const char* DriverName(Driver driver);
// Every driver, in DriverKeys() order.
const std::vector<Driver>& AllDrivers();

struct BodyParameters {
  Sex sex = Sex::kMale;
  std::string id = "body";
  // Every key of TargetKeys() and DriverKeys(), mm.
  std::map<std::string, double> dimensions_mm;
  // Angle between each arm (shoulder to wrist) and the vertical, in the
  // frontal plane, degrees: 0 hangs, 90 is a T-pose. 25..70 (closer to the
  // body, the arms of large people press into the chest).
  double arm_abduction_deg = 40;
  // Angle between each leg (hip joint to ankle) and the vertical, in the
  // frontal plane, degrees; the feet stand apart by about
  // 2 * (hip joint spacing / 2 + leg length * sin(angle)). 0..15.
  double leg_spread_deg = 8;

  double at(const std::string& key) const;  // InputError naming the key when absent
  double at(Driver driver) const { return at(DriverName(driver)); }
  std::map<std::string, double> Targets() const;  // the TargetKeys() entries
  // Every dimension present and within range, angles within range; InputError
  // "<id>: dimensions_mm.<key>: ..." otherwise.
  void Check() const;
};

// The nine measurements the generator reproduces, in BodyMeasurementKeys()
// order: stature, chest, waist, hip, neck and thigh girths, crotch height, arm
// length, shoulder breadth. It measures the other BodyMeasurementKeys(sex) on
// its mesh without fitting them.
const std::vector<std::string>& TargetKeys();
// The shape drivers (ANSUR II variables that are not targets), in table order.
const std::vector<std::string>& DriverKeys();
bool IsTargetKey(const std::string& key);
bool IsDriverKey(const std::string& key);
// The ANSUR II variable behind a key ("hip_girth" -> "buttockcircumference";
// arm_length -> "acromionradialelength + radialestylionlength").
std::string DimensionAnsurName(const std::string& key);

// The ANSUR II multivariate normal of one sex.
class BodyDistribution {
 public:
  explicit BodyDistribution(Sex sex);
  static const BodyDistribution& For(Sex sex);  // cached

  Sex sex() const { return sex_; }
  // The variables (ANSUR II keys; arm_length is not among them).
  const std::vector<std::string>& keys() const { return keys_; }
  int num_variables() const { return int(keys_.size()); }
  int Index(const std::string& key) const;  // -1 when not a variable
  const Eigen::VectorXd& mean() const { return mean_; }
  const Eigen::VectorXd& sd() const { return sd_; }
  const Eigen::VectorXd& median() const { return median_; }
  const Eigen::MatrixXd& covariance() const { return covariance_; }
  int num_subjects() const { return num_subjects_; }

  // Mean and SD of any dimension key, arm_length included.
  double Mean(const std::string& key) const;
  double Sd(const std::string& key) const;
  double Median(const std::string& key) const;
  // The values allowed in a body description: mean +- 5 SD, rounded to whole mm.
  double Lowest(const std::string& key) const;
  double Highest(const std::string& key) const;

  // Every dimension (variables and arm_length) at the conditional mean given
  // `given` (any dimension keys, arm_length included). The given values are
  // returned unchanged. InputError naming a key that is unknown, or
  // "<key>: ... contradicts ..." when the given values are linearly dependent
  // (arm_length together with both upper_arm_length and forearm_length).
  std::map<std::string, double> ConditionalMean(const std::map<std::string, double>& given) const;
  // A draw of every dimension, truncated at +-3 SD in every variable (redrawn
  // whole until no variable lies further out). Reproducible: uses only `random`.
  std::map<std::string, double> Sample(Random& random) const;

 private:
  Sex sex_;
  int num_subjects_ = 0;
  std::vector<std::string> keys_;
  Eigen::VectorXd mean_, sd_, median_;
  Eigen::MatrixXd covariance_;
  Eigen::MatrixXd cholesky_;  // lower triangular, covariance = L L^T
};

// ANSUR II medians of the nine targets (arm_length: the median of the
// per-subject sum), every driver at the conditional mean given them.
BodyParameters MedianBody(Sex sex);
// Subject `index` of a sampled population with `seed`: a draw from the ANSUR II
// multivariate normal of `sex` (see BodyDistribution::Sample), id
// "<M|F>-<seed>-<index>". The same (sex, seed, index) always gives the same body.
BodyParameters SampleBody(Sex sex, std::uint64_t seed, int index);
BodyParameters SampleBody(Sex sex, Random& random, const std::string& id);

// A body description (format/body.md): {"format_name": "polescan-body",
// "format_version": "1.0.0", "sex", "id", "targets_mm", "drivers_mm",
// "arm_abduction_deg", "leg_spread_deg"}. Unknown keys and values out of range
// are InputErrors naming the file and the field.
BodyParameters ParseBodyParameters(const JsonDocument& document);
BodyParameters LoadBodyParameters(const std::string& path);
// The description of fully specified parameters (every target and driver), which
// ParseBodyParameters reads back to the same parameters.
nlohmann::json BodyParametersToJson(const BodyParameters& parameters);

inline constexpr char kBodyFormatName[] = "polescan-body";
inline constexpr int kBodyFormatMajor = 1;
inline constexpr char kBodyFormatVersion[] = "1.0.0";

}  // namespace polescan
