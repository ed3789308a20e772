#include "polescan/body/body_parameters.h"

#include <cmath>
#include <filesystem>
#include <set>

#include <fmt/format.h>

#include "polescan/body/ansur2_statistics.h"
#include "polescan/measure/body_measurements.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

constexpr char kUpperArm[] = "upper_arm_length";
constexpr char kForearm[] = "forearm_length";

// Lower-triangular L with m = L L^T, by plain loops in a fixed order (no
// blocking or vectorisation that could change the last bits between library
// versions). Returns false when m is not positive definite.
bool Cholesky(const Eigen::MatrixXd& m, Eigen::MatrixXd* l) {
  const int n = int(m.rows());
  *l = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j) {
    double d = m(j, j);
    for (int k = 0; k < j; ++k) d -= (*l)(j, k) * (*l)(j, k);
    if (!(d > 1e-12 * std::max(1.0, m(j, j)))) return false;
    (*l)(j, j) = std::sqrt(d);
    for (int i = j + 1; i < n; ++i) {
      double s = m(i, j);
      for (int k = 0; k < j; ++k) s -= (*l)(i, k) * (*l)(j, k);
      (*l)(i, j) = s / (*l)(j, j);
    }
  }
  return true;
}

// Solves L L^T x = b.
Eigen::VectorXd CholeskySolve(const Eigen::MatrixXd& l, const Eigen::VectorXd& b) {
  const int n = int(l.rows());
  Eigen::VectorXd y(n), x(n);
  for (int i = 0; i < n; ++i) {
    double s = b(i);
    for (int k = 0; k < i; ++k) s -= l(i, k) * y(k);
    y(i) = s / l(i, i);
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = y(i);
    for (int k = i + 1; k < n; ++k) s -= l(k, i) * x(k);
    x(i) = s / l(i, i);
  }
  return x;
}

std::string SexLetter(Sex sex) { return sex == Sex::kMale ? "M" : "F"; }

}  // namespace

const std::vector<std::string>& TargetKeys() {
  static const std::vector<std::string> keys = {kStature,    kChestGirth,   kWaistGirth, kHipGirth,       kNeckGirth,
                                                kThighGirth, kCrotchHeight, kArmLength,  kShoulderBreadth};
  return keys;
}

const std::vector<std::string>& DriverKeys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out;
    const Ansur2Table& table = Ansur2TableFor(Sex::kMale);
    for (int i = 0; i < table.num_variables; ++i) {
      if (!IsTargetKey(table.keys[i])) out.push_back(table.keys[i]);
    }
    return out;
  }();
  return keys;
}

const char* DriverName(Driver driver) {
  switch (driver) {
    case Driver::kUpperArmLength: return "upper_arm_length";
    case Driver::kForearmLength: return "forearm_length";
    case Driver::kChestHeight: return "chest_height";
    case Driver::kWaistHeight: return "waist_height";
    case Driver::kButtockHeight: return "buttock_height";
    case Driver::kAcromionHeight: return "acromion_height";
    case Driver::kCervicaleHeight: return "cervicale_height";
    case Driver::kAxillaHeight: return "axilla_height";
    case Driver::kSuprasternaleHeight: return "suprasternale_height";
    case Driver::kTenthRibHeight: return "tenth_rib_height";
    case Driver::kTrochanterHeight: return "trochanter_height";
    case Driver::kKneeHeight: return "knee_height";
    case Driver::kAnkleHeight: return "ankle_height";
    case Driver::kChestBreadth: return "chest_breadth";
    case Driver::kChestDepth: return "chest_depth";
    case Driver::kWaistBreadth: return "waist_breadth";
    case Driver::kWaistDepth: return "waist_depth";
    case Driver::kHipBreadth: return "hip_breadth";
    case Driver::kButtockDepth: return "buttock_depth";
    case Driver::kBideltoidBreadth: return "bideltoid_breadth";
    case Driver::kNeckBaseGirth: return "neck_base_girth";
    case Driver::kHeadGirth: return "head_girth";
    case Driver::kHeadBreadth: return "head_breadth";
    case Driver::kHeadLength: return "head_length";
    case Driver::kTragionTopOfHead: return "tragion_top_of_head";
    case Driver::kMentonSellionLength: return "menton_sellion_length";
    case Driver::kBicepsGirthFlexed: return "biceps_girth_flexed";
    case Driver::kForearmGirthFlexed: return "forearm_girth_flexed";
    case Driver::kWristGirth: return "wrist_girth";
    case Driver::kLowerThighGirth: return "lower_thigh_girth";
    case Driver::kCalfGirth: return "calf_girth";
    case Driver::kAnkleGirth: return "ankle_girth";
    case Driver::kHandLength: return "hand_length";
    case Driver::kHandBreadth: return "hand_breadth";
    case Driver::kPalmLength: return "palm_length";
    case Driver::kFootLength: return "foot_length";
    case Driver::kFootBreadth: return "foot_breadth";
    case Driver::kHeelBreadth: return "heel_breadth";
  }
  return "?";
}

const std::vector<Driver>& AllDrivers() {
  static const std::vector<Driver> drivers = {
      Driver::kUpperArmLength, Driver::kForearmLength, Driver::kChestHeight, Driver::kWaistHeight,
      Driver::kButtockHeight, Driver::kAcromionHeight, Driver::kCervicaleHeight, Driver::kAxillaHeight,
      Driver::kSuprasternaleHeight, Driver::kTenthRibHeight, Driver::kTrochanterHeight, Driver::kKneeHeight,
      Driver::kAnkleHeight, Driver::kChestBreadth, Driver::kChestDepth, Driver::kWaistBreadth, Driver::kWaistDepth,
      Driver::kHipBreadth, Driver::kButtockDepth, Driver::kBideltoidBreadth, Driver::kNeckBaseGirth,
      Driver::kHeadGirth, Driver::kHeadBreadth, Driver::kHeadLength, Driver::kTragionTopOfHead,
      Driver::kMentonSellionLength, Driver::kBicepsGirthFlexed, Driver::kForearmGirthFlexed, Driver::kWristGirth,
      Driver::kLowerThighGirth, Driver::kCalfGirth, Driver::kAnkleGirth, Driver::kHandLength, Driver::kHandBreadth,
      Driver::kPalmLength, Driver::kFootLength, Driver::kFootBreadth, Driver::kHeelBreadth,
  };
  return drivers;
}

bool IsTargetKey(const std::string& key) {
  const auto& keys = TargetKeys();
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

bool IsDriverKey(const std::string& key) {
  const auto& keys = DriverKeys();
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

std::string DimensionAnsurName(const std::string& key) {
  if (key == kArmLength) return "acromionradialelength + radialestylionlength";
  const Ansur2Table& table = Ansur2TableFor(Sex::kMale);
  for (int i = 0; i < table.num_variables; ++i) {
    if (key == table.keys[i]) return table.ansur_names[i];
  }
  throw InputError::At("", key, "not a body dimension");
}

// ---- BodyDistribution ----

BodyDistribution::BodyDistribution(Sex sex) : sex_(sex) {
  const Ansur2Table& t = Ansur2TableFor(sex);
  const int n = t.num_variables;
  num_subjects_ = t.num_subjects;
  keys_.assign(t.keys, t.keys + n);
  mean_ = Eigen::Map<const Eigen::VectorXd>(t.mean_mm, n);
  sd_ = Eigen::Map<const Eigen::VectorXd>(t.sd_mm, n);
  median_ = Eigen::Map<const Eigen::VectorXd>(t.median_mm, n);
  covariance_.resize(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) covariance_(i, j) = t.correlation[i * n + j] * sd_(i) * sd_(j);
  }
  if (!Cholesky(covariance_, &cholesky_)) throw InternalError("ANSUR II covariance is not positive definite");
}

const BodyDistribution& BodyDistribution::For(Sex sex) {
  static const BodyDistribution male(Sex::kMale), female(Sex::kFemale);
  return sex == Sex::kMale ? male : female;
}

int BodyDistribution::Index(const std::string& key) const {
  for (int i = 0; i < num_variables(); ++i) {
    if (keys_[std::size_t(i)] == key) return i;
  }
  return -1;
}

double BodyDistribution::Mean(const std::string& key) const {
  if (key == kArmLength) return mean_(Index(kUpperArm)) + mean_(Index(kForearm));
  const int i = Index(key);
  if (i < 0) throw InputError::At("", key, "not a body dimension");
  return mean_(i);
}

double BodyDistribution::Sd(const std::string& key) const {
  if (key == kArmLength) {
    const int u = Index(kUpperArm), f = Index(kForearm);
    return std::sqrt(covariance_(u, u) + covariance_(f, f) + 2 * covariance_(u, f));
  }
  const int i = Index(key);
  if (i < 0) throw InputError::At("", key, "not a body dimension");
  return sd_(i);
}

double BodyDistribution::Median(const std::string& key) const {
  if (key == kArmLength) return Ansur2TableFor(sex_).arm_length_median_mm;
  const int i = Index(key);
  if (i < 0) throw InputError::At("", key, "not a body dimension");
  return median_(i);
}

double BodyDistribution::Lowest(const std::string& key) const { return std::round(Mean(key) - 5 * Sd(key)); }
double BodyDistribution::Highest(const std::string& key) const { return std::round(Mean(key) + 5 * Sd(key)); }

std::map<std::string, double> BodyDistribution::ConditionalMean(const std::map<std::string, double>& given) const {
  const int n = num_variables();
  // Each given value is a linear constraint a . x = b on the variables.
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> values;
  const bool both_parts = given.count(kUpperArm) && given.count(kForearm);
  for (const auto& [key, value] : given) {
    Eigen::VectorXd a = Eigen::VectorXd::Zero(n);
    if (key == kArmLength) {
      if (both_parts) {
        throw InputError::At("", kArmLength, "contradicts upper_arm_length and forearm_length given together "
                                             "(arm_length is their sum); give two of the three");
      }
      a(Index(kUpperArm)) = 1;
      a(Index(kForearm)) = 1;
    } else {
      const int i = Index(key);
      if (i < 0) throw InputError::At("", key, "not a body dimension");
      a(i) = 1;
    }
    rows.push_back(a);
    values.push_back(value);
  }
  Eigen::VectorXd x = mean_;
  if (!rows.empty()) {
    const int m = int(rows.size());
    Eigen::MatrixXd a(m, n);
    Eigen::VectorXd residual(m);
    for (int r = 0; r < m; ++r) {
      a.row(r) = rows[std::size_t(r)].transpose();
      residual(r) = values[std::size_t(r)] - rows[std::size_t(r)].dot(mean_);
    }
    // x = mean + S A^T (A S A^T)^-1 (b - A mean), with loops in a fixed order.
    Eigen::MatrixXd sat = Eigen::MatrixXd::Zero(n, m);
    for (int i = 0; i < n; ++i) {
      for (int r = 0; r < m; ++r) {
        double s = 0;
        for (int k = 0; k < n; ++k) s += covariance_(i, k) * a(r, k);
        sat(i, r) = s;
      }
    }
    Eigen::MatrixXd asat(m, m);
    for (int r = 0; r < m; ++r) {
      for (int c = 0; c < m; ++c) {
        double s = 0;
        for (int k = 0; k < n; ++k) s += a(r, k) * sat(k, c);
        asat(r, c) = s;
      }
    }
    Eigen::MatrixXd l;
    if (!Cholesky(asat, &l)) throw InputError("body dimensions: the given values are linearly dependent");
    const Eigen::VectorXd lambda = CholeskySolve(l, residual);
    for (int i = 0; i < n; ++i) {
      double s = 0;
      for (int r = 0; r < m; ++r) s += sat(i, r) * lambda(r);
      x(i) += s;
    }
  }
  std::map<std::string, double> out;
  for (int i = 0; i < n; ++i) out[keys_[std::size_t(i)]] = x(i);
  out[kArmLength] = x(Index(kUpperArm)) + x(Index(kForearm));
  for (const auto& [key, value] : given) out[key] = value;  // exactly as given
  return out;
}

std::map<std::string, double> BodyDistribution::Sample(Random& random) const {
  const int n = num_variables();
  Eigen::VectorXd x(n);
  for (int attempt = 0;; ++attempt) {
    Eigen::VectorXd z(n);
    for (int i = 0; i < n; ++i) z(i) = random.Normal();
    bool inside = true;
    for (int i = 0; i < n; ++i) {
      double s = mean_(i);
      for (int k = 0; k <= i; ++k) s += cholesky_(i, k) * z(k);
      x(i) = s;
      inside = inside && std::abs(s - mean_(i)) <= 3 * sd_(i);
    }
    if (inside) break;
    if (attempt > 10000) throw InternalError("body sampling: no draw within 3 SD after 10000 attempts");
  }
  std::map<std::string, double> out;
  for (int i = 0; i < n; ++i) out[keys_[std::size_t(i)]] = x(i);
  out[kArmLength] = x(Index(kUpperArm)) + x(Index(kForearm));
  return out;
}

// ---- BodyParameters ----

double BodyParameters::at(const std::string& key) const {
  auto it = dimensions_mm.find(key);
  if (it == dimensions_mm.end()) throw InputError::At(id, "dimensions_mm." + key, "missing");
  return it->second;
}

std::map<std::string, double> BodyParameters::Targets() const {
  std::map<std::string, double> out;
  for (const std::string& key : TargetKeys()) out[key] = at(key);
  return out;
}

void BodyParameters::Check() const {
  const BodyDistribution& d = BodyDistribution::For(sex);
  std::set<std::string> known;
  for (const auto* list : {&TargetKeys(), &DriverKeys()}) {
    for (const std::string& key : *list) {
      known.insert(key);
      const double value = at(key);
      if (!std::isfinite(value) || value < d.Lowest(key) || value > d.Highest(key)) {
        throw InputError::At(id, "dimensions_mm." + key,
                             fmt::format("{:g} mm is outside [{:g}, {:g}] (ANSUR II {} mean +- 5 SD)", value,
                                         d.Lowest(key), d.Highest(key), ToString(sex)));
      }
    }
  }
  for (const auto& [key, value] : dimensions_mm) {
    if (!known.count(key)) throw InputError::At(id, "dimensions_mm." + key, "not a body dimension");
  }
  if (!(arm_abduction_deg >= 25 && arm_abduction_deg <= 70)) {
    throw InputError::At(id, "arm_abduction_deg", fmt::format("{:g} is outside [25, 70]", arm_abduction_deg));
  }
  if (!(leg_spread_deg >= 0 && leg_spread_deg <= 15)) {
    throw InputError::At(id, "leg_spread_deg", fmt::format("{:g} is outside [0, 15]", leg_spread_deg));
  }
  if (id.empty()) throw InputError::At("", "id", "must not be empty");
}

BodyParameters MedianBody(Sex sex) {
  const BodyDistribution& d = BodyDistribution::For(sex);
  std::map<std::string, double> targets;
  for (const std::string& key : TargetKeys()) targets[key] = d.Median(key);
  BodyParameters p;
  p.sex = sex;
  p.id = sex == Sex::kMale ? "median-male" : "median-female";
  p.dimensions_mm = d.ConditionalMean(targets);
  return p;
}

BodyParameters SampleBody(Sex sex, Random& random, const std::string& id) {
  BodyParameters p;
  p.sex = sex;
  p.id = id;
  p.dimensions_mm = BodyDistribution::For(sex).Sample(random);
  return p;
}

BodyParameters SampleBody(Sex sex, std::uint64_t seed, int index) {
  // One independent stream per (sex, index): subject 12 is the same whether or
  // not subjects 0..11 were drawn.
  Random random(SeedFrom("polescan-body/" + ToString(sex) + "/" + std::to_string(index), seed));
  return SampleBody(sex, random, fmt::format("{}-{}-{:04d}", SexLetter(sex), seed, index));
}

BodyParameters ParseBodyParameters(const JsonDocument& document) {
  const JsonField root = document.root();
  root.RejectUnknownKeys({"format_name", "format_version", "sex", "id", "targets_mm", "drivers_mm",
                          "arm_abduction_deg", "leg_spread_deg", "comment"});
  if (root["format_name"].String() != kBodyFormatName) {
    root["format_name"].Fail("expected \"" + std::string(kBodyFormatName) + "\"");
  }
  const std::string version = root["format_version"].String();
  if (version.empty() || std::atoi(version.c_str()) != kBodyFormatMajor || version.find('.') == std::string::npos) {
    root["format_version"].Fail("unsupported version \"" + version + "\" (this reader knows major version " +
                                std::to_string(kBodyFormatMajor) + ")");
  }
  BodyParameters p;
  const std::string sex_text = root["sex"].OneOf({"male", "female"});
  p.sex = SexFromString(sex_text);
  const BodyDistribution& d = BodyDistribution::For(p.sex);
  if (auto id = root.Optional("id")) {
    p.id = id->String();
    if (p.id.empty()) id->Fail("must not be empty");
  } else {
    p.id = std::filesystem::path(root.file()).stem().string();
    if (p.id.empty()) p.id = "body";
  }
  std::map<std::string, double> given;
  auto read_values = [&](const char* section, bool targets) {
    const auto field = root.Optional(section);
    if (!field) return;
    if (!field->IsObject()) field->Fail("expected an object of dimensions in mm");
    for (const std::string& key : field->Keys()) {
      const JsonField value = (*field)[key];
      if (targets && !IsTargetKey(key)) {
        value.Fail(IsDriverKey(key) ? "is a driver, not a target: put it in drivers_mm"
                                    : "unknown target (targets are stature, chest_girth, waist_girth, hip_girth, "
                                      "neck_girth, thigh_girth, crotch_height, arm_length, shoulder_breadth)");
      }
      if (!targets && !IsDriverKey(key)) {
        value.Fail(IsTargetKey(key) ? "is a target, not a driver: put it in targets_mm"
                                    : "unknown driver (see format/body.md for the list)");
      }
      given[key] = value.NumberIn(d.Lowest(key), d.Highest(key));
    }
  };
  read_values("targets_mm", true);
  read_values("drivers_mm", false);
  try {
    p.dimensions_mm = d.ConditionalMean(given);
  } catch (const InputError& e) {
    throw InputError::At(root.file(), "", e.what());
  }
  if (auto a = root.Optional("arm_abduction_deg")) p.arm_abduction_deg = a->NumberIn(25, 70);
  if (auto l = root.Optional("leg_spread_deg")) p.leg_spread_deg = l->NumberIn(0, 15);
  // Conditional means of unspecified values stay well inside the ranges; check anyway.
  try {
    p.Check();
  } catch (const InputError& e) {
    throw InputError::At(root.file(), "", e.what());
  }
  return p;
}

BodyParameters LoadBodyParameters(const std::string& path) { return ParseBodyParameters(JsonDocument::Load(path)); }

nlohmann::json BodyParametersToJson(const BodyParameters& p) {
  nlohmann::json out = {{"format_name", kBodyFormatName}, {"format_version", kBodyFormatVersion},
                        {"sex", ToString(p.sex)}, {"id", p.id}, {"arm_abduction_deg", p.arm_abduction_deg},
                        {"leg_spread_deg", p.leg_spread_deg}};
  nlohmann::json targets = nlohmann::json::object(), drivers = nlohmann::json::object();
  for (const std::string& key : TargetKeys()) targets[key] = p.at(key);
  for (const std::string& key : DriverKeys()) {
    // upper_arm_length and forearm_length would contradict arm_length when all
    // three were given; the split is carried by upper_arm_length alone.
    if (key == kForearm) continue;
    drivers[key] = p.at(key);
  }
  out["targets_mm"] = targets;
  out["drivers_mm"] = drivers;
  return out;
}

}  // namespace polescan
