#include "polescan/simulate/acquire.h"

#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <queue>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "polescan/bundle/truth_bundle.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/simulate/ray_scene.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"
#include "polescan/util/random.h"
#include "polescan/util/time.h"
#include "polescan/util/timer.h"

namespace polescan {

bool RigErrorOptions::Check(std::string* why) const {
  if (!(pole_position_mm >= 0 && pole_heading_deg >= 0 && mount_angle_deg >= 0 && mount_position_mm >= 0 && scale >= 0)) {
    if (why) *why = "rig error sigmas and scale must be >= 0";
    return false;
  }
  return true;
}

bool AcquireOptions::Check(std::string* why) const {
  if (!render.Check(why) || !sway.Check(why) || !rig_error.Check(why) || !writer.Check(why)) return false;
  if (subject_id.empty() || session_id.empty()) {
    if (why) *why = "subject_id and session_id must not be empty";
    return false;
  }
  if (!IsUtcIso8601(created_utc)) {
    if (why) *why = "created_utc \"" + created_utc + "\" is not ISO 8601 UTC";
    return false;
  }
  return true;
}

std::string AcquireSummary::BriefReport() const {
  std::ostringstream out;
  out << fmt::format("capture {:.2f} s of scanner time; rendered in {:.2f} s, total {:.2f} s; bundle {:.1f} MB\n",
                     capture_duration_s, render_seconds, total_seconds, bundle_bytes / 1e6);
  out << "  rangefinder  slot      hit      lit  shadowed  interfered\n";
  for (const View& v : views) {
    out << fmt::format("  {:<11}  {:>4}  {:>7}  {:>7}  {:>8}  {:>10}\n", v.id, v.time_slot, v.hit_pixels, v.lit_pixels,
                       v.shadowed_pixels, v.interfered_pixels);
  }
  return out.str();
}

namespace {

Eigen::Matrix3d SmallRotation(Random& random, double sigma_rad) {
  const Eigen::Vector3d w(sigma_rad * random.Normal(), sigma_rad * random.Normal(), sigma_rad * random.Normal());
  if (w.norm() == 0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
}

// Frames waiting for the writer thread (HDF5 calls stay on that one thread).
struct WriteJob {
  int rangefinder = 0;
  std::vector<ImageU16> frames;
  ImageU16 texture;
};

class WriterThread {
 public:
  WriterThread(CaptureWriter& writer, const CaptureMetadata& metadata) : writer_(writer), metadata_(metadata) {
    thread_ = std::thread([this] { Loop(); });
  }
  ~WriterThread() { Finish(); }
  void Push(WriteJob job) {
    std::unique_lock<std::mutex> lock(mutex_);
    space_.wait(lock, [this] { return queue_.size() < 2 || failed_; });
    if (failed_) return;
    queue_.push(std::move(job));
    ready_.notify_one();
  }
  // Waits for the queue to drain; rethrows a failure of the writer.
  void Finish() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
      ready_.notify_one();
    }
    if (thread_.joinable()) thread_.join();
    if (error_) {
      auto e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
  }

 private:
  void Loop() {
    for (;;) {
      WriteJob job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        ready_.wait(lock, [this] { return !queue_.empty() || done_; });
        if (queue_.empty()) return;
        job = std::move(queue_.front());
        queue_.pop();
        space_.notify_one();
      }
      try {
        const RangefinderCapture& rf = metadata_.rangefinders[std::size_t(job.rangefinder)];
        const bool eight_bit = rf.pixel_type() == PixelType::kUint8;
        for (std::size_t f = 0; f < job.frames.size(); ++f) {
          if (eight_bit) writer_.WriteFrame(job.rangefinder, int(f), ToEightBit(job.frames[f]));
          else writer_.WriteFrame(job.rangefinder, int(f), job.frames[f]);
        }
        if (eight_bit) writer_.WriteTexture(job.rangefinder, ToEightBit(job.texture));
        else writer_.WriteTexture(job.rangefinder, job.texture);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        error_ = std::current_exception();
        failed_ = true;
        space_.notify_all();
        return;
      }
    }
  }
  static ImageU8 ToEightBit(const ImageU16& image) {
    ImageU8 out(image.width, image.height, image.channels);
    for (std::size_t i = 0; i < image.data.size(); ++i) out.data[i] = std::uint8_t(image.data[i]);
    return out;
  }
  CaptureWriter& writer_;
  const CaptureMetadata& metadata_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable ready_, space_;
  std::queue<WriteJob> queue_;
  bool done_ = false, failed_ = false;
  std::exception_ptr error_;
};

}  // namespace

std::vector<Rigid3d> TrueCameraPoses(const Rig& physical, const RigErrorOptions& errors, const std::string& session_id) {
  Random random(SeedFrom("rig-error/" + physical.rig_id + "/" + session_id));
  const double deg = M_PI / 180 * errors.scale;
  const double mm = errors.scale;
  std::map<std::string, Rigid3d> pole_error;  // world_from_world': a pole displaced and turned about its own axis
  for (const Pole& pole : physical.poles) {
    const Eigen::Vector3d shift(mm * errors.pole_position_mm * random.Normal(), mm * errors.pole_position_mm * random.Normal(), 0);
    const Eigen::Matrix3d turn =
        Eigen::AngleAxisd(deg * errors.pole_heading_deg * random.Normal(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d at(pole.position_mm.x(), pole.position_mm.y(), 0);
    pole_error[pole.id] = Rigid3d(turn, at + shift - turn * at);
  }
  std::vector<Rigid3d> poses;
  for (const Rangefinder& rf : physical.rangefinders) {
    const Rigid3d mount(SmallRotation(random, deg * errors.mount_angle_deg),
                        Eigen::Vector3d(mm * errors.mount_position_mm * random.Normal(),
                                        mm * errors.mount_position_mm * random.Normal(),
                                        mm * errors.mount_position_mm * random.Normal()));
    poses.push_back(pole_error[rf.pole] * rf.world_from_camera * mount);
  }
  return poses;
}

AcquireSummary RunAcquire(const Rig& described, const Rig& physical, const Subject& subject,
                          const AcquireOptions& options, const Provenance& provenance, const std::string& bundle_path,
                          const std::string& truth_folder) {
  const Stopwatch stopwatch;
  std::string why;
  if (!options.Check(&why)) throw InputError("acquire: " + why);
  if (physical.rangefinders.size() != described.rangefinders.size()) {
    throw InputError("the physical rig " + physical.rig_id + " and the described rig " + described.rig_id +
                     " have different rangefinders");
  }
  for (std::size_t r = 0; r < described.rangefinders.size(); ++r) {
    if (physical.rangefinders[r].id != described.rangefinders[r].id) {
      throw InputError("physical rig rangefinder " + physical.rangefinders[r].id + " is not described rangefinder " +
                       described.rangefinders[r].id);
    }
  }
  const TriangleMesh& mesh = subject.mesh();
  const MeshTopology topology = AnalyzeTopology(mesh);
  if (mesh.faces.empty()) throw InputError("subject " + subject.description() + ": the mesh is empty");
  if (!topology.IsClosedManifold()) {
    throw InputError("subject " + subject.description() + ": the mesh is not a closed surface (" + topology.Describe() + ")");
  }
  if (!std::filesystem::is_directory(truth_folder)) {
    throw InputError::At(truth_folder, "", "truth folder does not exist");
  }

  CaptureHeader header;
  header.created_utc = options.created_utc;
  header.writer = provenance.tool + " " + provenance.version + " (" + provenance.git_revision + ")";
  header.subject_id = options.subject_id;
  header.session_id = options.session_id;
  header.kind = subject.kind();
  const CaptureMetadata metadata = MakeCaptureMetadata(described, header, provenance, 3);

  const std::vector<Rigid3d> true_poses = TrueCameraPoses(physical, options.rig_error, options.session_id);
  const RayScene scene(mesh);

  // Nothing to capture: an error before anything is written.
  double best_visible = 0;
  for (std::size_t r = 0; r < metadata.rangefinders.size(); ++r) {
    best_visible = std::max(best_visible, VisibleFraction(scene, metadata.rangefinders[r].camera, true_poses[r], 16));
  }
  if (best_visible == 0) {
    throw InputError("subject " + subject.description() + " is outside every camera's view (bounding box " +
                     fmt::format("{:.0f} {:.0f} {:.0f} .. {:.0f} {:.0f} {:.0f} mm", mesh.Min().x(), mesh.Min().y(),
                                 mesh.Min().z(), mesh.Max().x(), mesh.Max().y(), mesh.Max().z()) + ")");
  }

  // Sway: one pose per frame of every slot (constant within a slot unless within_slot).
  const bool sways = subject.kind() == CaptureKind::kSubject;
  SwayOptions sway = options.sway;
  if (!sways) sway.scale = 0;
  std::vector<double> times;
  for (int slot = 0; slot < described.num_time_slots; ++slot) {
    for (int f = 0; f < described.sequence.num_frames(); ++f) {
      times.push_back(sway.within_slot ? described.FrameTime(slot, f) + 0.5 * described.timing.exposure_s
                                       : described.SlotStart(slot) + 0.5 * described.sequence.num_frames() *
                                                                        described.timing.frame_period_s);
    }
  }
  const std::vector<Rigid3d> world_from_subject =
      SampleSway(sway, subject.CentreOfMassHeight(), times, SeedFrom("sway/" + options.subject_id, options.seed));
  const int frames_per_slot = described.sequence.num_frames();

  CaptureWriter writer(bundle_path, metadata, options.writer);
  WriterThread writer_thread(writer, metadata);
  AcquireSummary summary;
  summary.capture_duration_s = described.CaptureDuration();
  std::vector<RangefinderTruth> truth;
  double render_seconds = 0;
  for (std::size_t r = 0; r < metadata.rangefinders.size(); ++r) {
    const RangefinderCapture& rf = metadata.rangefinders[r];
    const Rangefinder& physical_rf = physical.rangefinders[r];
    CameraSetup camera;
    camera.capture = &rf;
    camera.world_from_camera = true_poses[r];
    camera.camera_from_projector = physical_rf.camera_from_projector;
    camera.focus_distance_mm = physical_rf.convergence_mm;
    camera.reference_exposure_s = described.timing.exposure_s;
    std::vector<LightSource> lights;
    for (std::size_t j = 0; j < metadata.rangefinders.size(); ++j) {
      if (metadata.rangefinders[j].time_slot != rf.time_slot) continue;
      if (j == r) camera.own_light = int(lights.size());
      LightSource light;
      light.world_from_projector = true_poses[j] * physical.rangefinders[j].camera_from_projector;
      light.model = metadata.rangefinders[j].projector;
      light.sequence = &metadata.rangefinders[j].sequence;
      light.reference_distance_mm = physical.rangefinders[j].convergence_mm;
      lights.push_back(light);
    }
    std::vector<Rigid3d> subject_from_world;
    for (int f = 0; f < rf.num_frames(); ++f) {
      subject_from_world.push_back(world_from_subject[std::size_t(rf.time_slot * frames_per_slot + f)].Inverse());
    }
    const Rigid3d texture_pose = subject_from_world[std::size_t(rf.num_frames() / 2)];
    const Stopwatch render_stopwatch;
    RenderedView view = RenderCamera(scene, subject, camera, lights, subject_from_world, texture_pose, options.render,
                                     SeedFrom("capture/" + options.subject_id + "/" + rf.id, options.seed));
    render_seconds += render_stopwatch.Seconds();
    summary.views.push_back({rf.id, rf.time_slot, view.hit_pixels, view.lit_pixels, view.shadowed_pixels,
                             view.interfered_pixels});
    truth.push_back(std::move(view.truth));
    writer_thread.Push({int(r), std::move(view.frames), std::move(view.texture)});
    spdlog::debug("rendered {}", rf.id);
  }
  writer_thread.Finish();

  // Truth beside the capture, then the capture itself.
  namespace fs = std::filesystem;
  const fs::path folder(truth_folder);
  Provenance truth_provenance = provenance;
  nlohmann::json rig_truth = nlohmann::json::array();
  for (std::size_t r = 0; r < truth.size(); ++r) {
    rig_truth.push_back({{"id", truth[r].id},
                         {"world_from_camera", MatrixRowsJson(truth[r].world_from_camera)},
                         {"camera_from_projector", MatrixRowsJson(truth[r].camera_from_projector)},
                         {"nominal_world_from_camera", MatrixRowsJson(metadata.rangefinders[r].nominal_world_from_camera)}});
  }
  nlohmann::json sway_json = nlohmann::json::array();
  for (int slot = 0; slot < described.num_time_slots; ++slot) {
    nlohmann::json frames = nlohmann::json::array();
    for (int f = 0; f < frames_per_slot; ++f) {
      const std::size_t i = std::size_t(slot * frames_per_slot + f);
      if (sway.within_slot || f == 0) frames.push_back({{"time_s", times[i]}, {"world_from_subject", MatrixRowsJson(world_from_subject[i])}});
    }
    sway_json.push_back({{"slot", slot}, {"poses", frames}});
  }
  const nlohmann::json subject_truth = subject.TruthJson();
  const nlohmann::json truth_json = {{"format_name", "polescan-truth"},
                                     {"format_version", "1.0.0"},
                                     {"subject_id", options.subject_id},
                                     {"session_id", options.session_id},
                                     {"rig_id", described.rig_id},
                                     {"physical_rig_id", physical.rig_id},
                                     {"kind", ToString(subject.kind())},
                                     {"description", subject.description()},
                                     {"seed", options.seed},
                                     {"capture", fs::path(bundle_path).filename().string()},
                                     {"rangefinders", rig_truth},
                                     {"sway", {{"within_slot", sway.within_slot}, {"slots", sway_json}}},
                                     {"subject", subject_truth},
                                     {"provenance", provenance.ToJson()}};
  // If anything below fails, remove the truth files this run wrote: no truth without its capture.
  std::vector<std::string> written;
  try {
    PlyWriteOptions ply;
    ply.comment = "polescan truth: subject surface at rest, world frame, mm";
    written.push_back((folder / "subject.ply").string());
    WritePly(written.back(), mesh, ply);
    // The same surface where polescan-fuse's clouds (and the meshes made from
    // them) have it: at the reference slot's pose.
    std::vector<int> slot_of_rangefinder;
    for (const Rangefinder& r : described.rangefinders) slot_of_rangefinder.push_back(r.time_slot);
    const int reference_slot = ReferenceTimeSlot(slot_of_rangefinder);
    TriangleMesh posed = mesh;
    posed.Transform(world_from_subject[std::size_t(reference_slot * frames_per_slot)]);
    ply.comment = fmt::format("polescan truth: subject surface at time slot {}'s pose (the frame of fused clouds), "
                              "world frame, mm", reference_slot);
    written.push_back((folder / "subject_posed.ply").string());
    WritePly(written.back(), posed, ply);
    written.push_back((folder / "range_truth.h5").string());
    WriteRangeTruth(written.back(), truth, truth_provenance);
    written.push_back((folder / "truth.json").string());
    WriteFileAtomically(written.back(), truth_json.dump(1) + "\n");
    if (subject_truth.contains("measurements_mm")) {
      written.push_back((folder / "measurements.json").string());
      WriteFileAtomically(written.back(), subject_truth.dump(1) + "\n");
    }
    writer.Commit();
  } catch (...) {
    for (const std::string& path : written) {
      std::error_code ignored;
      fs::remove(path, ignored);
    }
    throw;
  }
  summary.bundle_bytes = fs::file_size(bundle_path);
  summary.render_seconds = render_seconds;
  summary.total_seconds = stopwatch.Seconds();
  return summary;
}

}  // namespace polescan
