// The farm's decisions on their own, with a stand-in tool (a shell script) in
// place of polescan-poisson-mesh: when a stage runs, when it is up to date by
// content, how failures are recorded, retried or not.
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "polescan/farm/hash_cache.h"
#include "polescan/farm/process.h"
#include "polescan/farm/stage_runner.h"
#include "polescan/farm/study.h"
#include "polescan/util/error.h"
#include "polescan/util/sha256.h"

namespace fs = std::filesystem;

namespace polescan::farm {
namespace {

void Write(const std::string& path, const std::string& text) {
  if (fs::path(path).has_parent_path()) fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::int64_t MtimeNs(const std::string& path) {
  struct stat st {};
  ::stat(path.c_str(), &st);
  return std::int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
}

// A study folder in a temporary directory, made the current directory.
class FarmTest : public ::testing::Test {
 protected:
  void SetUp() override {
    old_ = fs::current_path();
    dir_ = fs::temp_directory_path() / ("polescan-farm-test-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "bin");
    fs::current_path(dir_);
  }
  void TearDown() override {
    fs::current_path(old_);
    fs::remove_all(dir_);
  }
  // bin/polescan-poisson-mesh: CLOUD --out MESH --threads N; appends a line to runs.txt each time.
  // MODE: "copy" (works), "bad" (exit 2), "crash" (exit 1), "silent" (exit 0, no output).
  void Tool(const std::string& mode) {
    const std::string path = (dir_ / "bin" / "polescan-poisson-mesh").string();
    std::string body = "#!/bin/sh\nif [ \"$1\" = --version ]; then echo 'polescan-poisson-mesh 0.0.0 (test)'; exit 0; fi\n"
                       "echo run >> " + (dir_ / "runs.txt").string() + "\n";
    if (mode == "copy") body += "cp \"$1\" \"$3\"\n";
    if (mode == "bad") body += "echo \"polescan-poisson-mesh: error: $1: vertex: bad\" >&2\nexit 2\n";
    if (mode == "crash") body += "echo 'polescan-poisson-mesh: internal error: boom' >&2\nexit 1\n";
    Write(path, body);
    fs::permissions(path, fs::perms::owner_all);
  }
  int Runs() {
    std::ifstream in(dir_ / "runs.txt");
    int n = 0;
    for (std::string line; std::getline(in, line);) ++n;
    return n;
  }
  StageOutcome Run(const std::vector<std::string>& flags = {}, bool slurm = false) {
    StageRequest request;
    request.stage = "poisson";
    request.stem = "S1";
    request.flags = flags;
    RunOptions options;
    options.bin_dir = (dir_ / "bin").string();
    options.slurm = slurm;
    std::ostringstream out;
    return RunStage(PlanStage(request), options, HashCache("work/.farm/sha256"), out);
  }
  fs::path old_, dir_;
};

TEST(FarmNames, SafeNames) {
  EXPECT_TRUE(IsSafeName("S0001"));
  EXPECT_TRUE(IsSafeName("cyl-2026_12.a"));
  EXPECT_FALSE(IsSafeName(""));
  EXPECT_FALSE(IsSafeName(".."));
  EXPECT_FALSE(IsSafeName("a/b"));
  EXPECT_FALSE(IsSafeName("-rf"));
  EXPECT_FALSE(IsSafeName("a b"));
  EXPECT_FALSE(IsSafeName("sessions"));
  EXPECT_FALSE(IsSafeName("a$b"));
  EXPECT_FALSE(IsSafeName(std::string(65, 'a')));
}

TEST_F(FarmTest, SubjectsCsvRowsAndErrors) {
  Write("subjects.csv", "subject_id,sex\nS1,male\n\nS2 , female\n");
  const auto rows = ReadSubjectsCsv("subjects.csv");
  EXPECT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows.at("S2"), "female");
  EXPECT_TRUE(ReadSubjectsCsv("absent.csv").empty());
  Write("bad.csv", "subject_id,sex\nS1,m\n");
  try {
    ReadSubjectsCsv("bad.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv: line 2"), std::string::npos) << e.what();
  }
  Write("twice.csv", "subject_id,sex\nS1,male\nS1,female\n");
  EXPECT_THROW(ReadSubjectsCsv("twice.csv"), InputError);
  Write("header.csv", "id,sex\n");
  EXPECT_THROW(ReadSubjectsCsv("header.csv"), InputError);
}

TEST_F(FarmTest, HashCacheFollowsContentNotTime) {
  Write("captures/a.h5", "one");
  const HashCache cache("work/.farm/sha256");
  EXPECT_EQ(cache.Sha256("captures/a.h5"), Sha256Hex("one"));
  EXPECT_TRUE(fs::exists("work/.farm/sha256/captures%2Fa.h5.sha256"));
  ::utimensat(AT_FDCWD, "captures/a.h5", nullptr, 0);
  EXPECT_EQ(cache.Sha256("captures/a.h5"), Sha256Hex("one"));
  Write("captures/a.h5", "two");  // same size, new content
  EXPECT_EQ(cache.Sha256("captures/a.h5"), Sha256Hex("two"));
  Write("work/.farm/sha256/captures%2Fa.h5.sha256", "garbage");
  EXPECT_EQ(cache.Sha256("captures/a.h5"), Sha256Hex("two"));
  EXPECT_THROW(cache.Sha256("captures/none.h5"), InputError);
}

TEST_F(FarmTest, WriteIfChangedKeepsTheTimeOfUnchangedContent) {
  EXPECT_TRUE(WriteIfChanged("work/.farm/flags/fuse", "a\n"));
  const auto before = MtimeNs("work/.farm/flags/fuse");
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_FALSE(WriteIfChanged("work/.farm/flags/fuse", "a\n"));
  EXPECT_EQ(MtimeNs("work/.farm/flags/fuse"), before);
  EXPECT_TRUE(WriteIfChanged("work/.farm/flags/fuse", "b\n"));
  EXPECT_EQ(Read("work/.farm/flags/fuse"), "b\n");
}

TEST_F(FarmTest, PlansUseStudyRelativePaths) {
  StageRequest fuse{"fuse", "S1", "s1", {}, "", {"--merge-cell-mm", "3"}};
  const StagePlan plan = PlanStage(fuse);
  EXPECT_EQ(plan.tool, "polescan-fuse");
  ASSERT_EQ(plan.inputs.size(), 2u);
  EXPECT_EQ(plan.inputs[1].path, "calibration/s1.json");
  EXPECT_EQ(plan.outputs, std::vector<std::string>{"work/S1/cloud.ply"});
  EXPECT_EQ(plan.arguments.back(), "3");
  StageRequest calibrate{"calibrate", "", "s1", {"cyl-a", "cyl-b"}, "", {}};
  EXPECT_NE(PlanStage(calibrate).problem.find("2 calibration captures"), std::string::npos);
  calibrate.calibration_stems = {};
  EXPECT_NE(PlanStage(calibrate).problem.find("no calibration capture"), std::string::npos);
  StageRequest measure{"measure", "S1", "", {}, "", {}};
  EXPECT_NE(PlanStage(measure).problem.find("subjects.csv"), std::string::npos);
  Write("truth/S1/truth.json", "{}");
  measure.sex = "female";
  const StagePlan with_truth = PlanStage(measure);
  EXPECT_TRUE(with_truth.problem.empty());
  EXPECT_EQ(with_truth.inputs.back().path, "truth/S1/truth.json");
  EXPECT_THROW(PlanStage({"fuse", "../x", "s1", {}, "", {}}), InputError);
  EXPECT_THROW(PlanStage({"paint", "S1", "", {}, "", {}}), InputError);
}

TEST_F(FarmTest, RunsOnceThenUpToDateByContent) {
  Tool("copy");
  Write("work/S1/cloud.ply", "cloud");
  EXPECT_EQ(Run(), StageOutcome::kRan);
  EXPECT_EQ(Read("work/S1/mesh.ply"), "cloud");
  EXPECT_TRUE(fs::exists("work/S1/.farm/poisson.key"));
  EXPECT_TRUE(fs::exists("work/S1/.farm/poisson.run.json"));
  EXPECT_EQ(Run(), StageOutcome::kUpToDate);
  ::utimensat(AT_FDCWD, "work/S1/cloud.ply", nullptr, 0);  // touched, unchanged
  EXPECT_EQ(Run(), StageOutcome::kUpToDate);
  EXPECT_EQ(Runs(), 1);
  EXPECT_EQ(Run({"--depth", "8"}), StageOutcome::kRan);  // an option changed
  EXPECT_EQ(Run({"--depth", "8"}), StageOutcome::kUpToDate);
  Write("work/S1/cloud.ply", "cloud 2");  // the input changed
  EXPECT_EQ(Run({"--depth", "8"}), StageOutcome::kRan);
  EXPECT_EQ(Read("work/S1/mesh.ply"), "cloud 2");
  Write("work/S1/mesh.ply", "altered");  // outputs are checked by key, not re-hashed: make sees it newer
  fs::remove("work/S1/mesh.ply");        // a missing output runs again
  EXPECT_EQ(Run({"--depth", "8"}), StageOutcome::kRan);
  EXPECT_EQ(Runs(), 4);
}

TEST_F(FarmTest, BadInputFailsOnceUntilTheInputChanges) {
  Tool("copy");
  Write("work/S1/cloud.ply", "cloud");
  EXPECT_EQ(Run(), StageOutcome::kRan);
  Tool("bad");
  Write("work/S1/cloud.ply", "broken");
  EXPECT_EQ(Run(), StageOutcome::kFailed);
  EXPECT_FALSE(fs::exists("work/S1/mesh.ply"));  // the old output is gone, not left stale
  EXPECT_FALSE(fs::exists("work/S1/.farm/poisson.key"));
  StageFailure failure;
  ASSERT_TRUE(ReadStageFailure("work/S1/.farm/poisson.failed", &failure));
  EXPECT_TRUE(failure.deterministic);
  EXPECT_NE(failure.line.find("vertex: bad"), std::string::npos) << failure.line;
  EXPECT_NE(failure.line.find("exit 2"), std::string::npos) << failure.line;
  EXPECT_EQ(Run(), StageOutcome::kFailedBefore);
  EXPECT_EQ(Runs(), 2);
  Tool("copy");
  Write("work/S1/cloud.ply", "fixed");
  EXPECT_EQ(Run(), StageOutcome::kRan);
  EXPECT_FALSE(fs::exists("work/S1/.farm/poisson.failed"));
}

TEST_F(FarmTest, InternalFailuresAndSilentToolsAreRetried) {
  Write("work/S1/cloud.ply", "cloud");
  Tool("crash");
  EXPECT_EQ(Run(), StageOutcome::kFailed);
  EXPECT_EQ(Run(), StageOutcome::kFailed);
  Tool("silent");
  EXPECT_EQ(Run(), StageOutcome::kFailed);
  StageFailure failure;
  ASSERT_TRUE(ReadStageFailure("work/S1/.farm/poisson.failed", &failure));
  EXPECT_NE(failure.line.find("without writing its outputs"), std::string::npos) << failure.line;
  EXPECT_EQ(Runs(), 3);
}

TEST_F(FarmTest, AStageAfterAFailedOneIsSkippedAndDropsStaleOutputs) {
  Tool("copy");
  Write("work/S1/cloud.ply", "cloud");
  EXPECT_EQ(Run(), StageOutcome::kRan);
  fs::remove("work/S1/cloud.ply");  // fuse failed this time
  Write("work/S1/.mesh.ply.partial-1-0", "left by a killed run");
  EXPECT_EQ(Run(), StageOutcome::kSkipped);
  EXPECT_FALSE(fs::exists("work/S1/mesh.ply"));
  EXPECT_FALSE(fs::exists("work/S1/.mesh.ply.partial-1-0"));
  EXPECT_FALSE(fs::exists("work/S1/.farm/poisson.key"));
}

// fit and measure run beside the mesh, at the niceness the farm adds to them.
TEST_F(FarmTest, StagesBesideTheMeshRunNicer) {
  StageRequest request;
  request.stem = "S1";
  request.sex = "female";
  for (const char* stage : {"decode", "fuse", "poisson", "fit", "measure"}) {
    request.stage = stage;
    request.session = "s";
    const bool beside = std::string(stage) == "fit" || std::string(stage) == "measure";
    EXPECT_EQ(PlanStage(request).beside_mesh, beside) << stage;
  }
  errno = 0;
  const int base = ::getpriority(PRIO_PROCESS, 0);
  ASSERT_EQ(errno, 0);
  const ProcessResult r = RunProcess({"/usr/bin/nice"}, "nice.txt", "", 7);
  ASSERT_TRUE(r.ok()) << r.Describe();
  EXPECT_EQ(std::stoi(Read("nice.txt")), std::min(19, base + 7));
  EXPECT_EQ(std::stoi((RunProcess({"/usr/bin/nice"}, "plain.txt", ""), Read("plain.txt"))), base);
  EXPECT_THROW(RunProcess({"/usr/bin/nice"}, "", "", 20), InternalError);
}

// srun exits 0 when a node failure killed its job step: the stage must still fail.
TEST_F(FarmTest, SrunReturningZeroWithoutAStatusIsAFailure) {
  Tool("copy");
  Write("work/S1/cloud.ply", "cloud");
  Write("fake/srun", "#!/bin/sh\necho 'srun: node vm died' >&2\nexit 0\n");
  fs::permissions("fake/srun", fs::perms::owner_all);
  const std::string old_path = std::getenv("PATH");
  ::setenv("PATH", ((dir_ / "fake").string() + ":" + old_path).c_str(), 1);
  const StageOutcome outcome = Run({}, true);
  ::setenv("PATH", old_path.c_str(), 1);
  EXPECT_EQ(outcome, StageOutcome::kFailed);
  EXPECT_FALSE(fs::exists("work/S1/mesh.ply"));
  StageFailure failure;
  ASSERT_TRUE(ReadStageFailure("work/S1/.farm/poisson.failed", &failure));
  EXPECT_NE(failure.line.find("left no status"), std::string::npos) << failure.line;
  EXPECT_FALSE(failure.deterministic);
  EXPECT_EQ(Runs(), 0);
}

}  // namespace
}  // namespace polescan::farm
