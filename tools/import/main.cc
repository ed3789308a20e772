// polescan-import IMAGE_DIR --sequence SEQ.json --calibration CAL.xml --out X.h5:
// a real structured-light capture (one camera, one projector) as a capture
// bundle with one rangefinder. Parsing only; the work is RunImport
// (src/polescan/import/import.h); the inputs are described in format/import.md.
#include <iostream>

#include <Eigen/Core>

#include "polescan/import/import.h"
#include "polescan/util/error.h"
#include "tools/common/cli.h"

int main(int argc, char** argv) {
  using namespace polescan;
  cli::Tool tool("import",
                 "Import a real structured-light capture (a folder of images from one camera and one projector, the "
                 "sequence they show, an OpenCV camera + projector calibration) as a capture bundle with one "
                 "rangefinder. The images are never modified; the same inputs give the same bytes. Inputs: "
                 "format/import.md.");
  CLI::App& app = tool.app();
  ImportOptions o;
  std::string kind = "subject", color = "luma";
  std::vector<double> world_from_camera;
  app.add_option("IMAGE_DIR", o.image_dir, "folder of the captured images (PNG, TIFF, BMP, JPEG; 8- or 16-bit)")
      ->required();
  app.add_option("--sequence", o.sequence_path,
                 "what each image shows (JSON): {\"preset\": \"opencv-graycode\", \"projector_width\": W, "
                 "\"projector_height\": H} or a rig sequence with the projector size")
      ->required();
  app.add_option("--calibration", o.calibration_path,
                 "camera + projector calibration (OpenCV FileStorage XML/YAML/JSON)")
      ->required();
  app.add_option("--out", o.out_path, "capture bundle to write (.h5); its folder must exist")->required();
  app.add_option("--pattern", o.pattern,
                 "shell pattern choosing the images, natural order (default: every image file of the folder)");
  app.add_option("--subject-id", o.subject_id, "subject_id (default: the bundle's file name)");
  app.add_option("--session-id", o.session_id, "session_id")->capture_default_str();
  app.add_option("--rig-id", o.rig_id, "rig_id")->capture_default_str();
  app.add_option("--created-utc", o.created_utc,
                 "capture time, ISO 8601 UTC (default 1970-01-01T00:00:00Z: unknown; never the clock or file dates)");
  app.add_option("--kind", kind, "subject or calibration-target")
      ->check(CLI::IsMember({"subject", "calibration-target"}))
      ->capture_default_str();
  app.add_option("--texture", o.texture,
                 "FRAME_OR_FILE: a frame number (0-based) or an image file of the frames' size (default: the white frame)");
  app.add_option("--pole-id", o.pole_id, "id of the one pole")->capture_default_str();
  app.add_option("--rangefinder-id", o.rangefinder_id, "id of the one rangefinder")->capture_default_str();
  app.add_option("--world-from-camera", world_from_camera,
                 "nominal_world_from_camera, 16 numbers row-major (default identity), mm")
      ->expected(16);
  app.add_option("--frame-period-s", o.frame_period_s, "seconds from one frame to the next")->capture_default_str();
  app.add_option("--exposure-s", o.exposure_s, "exposure per frame, seconds")->capture_default_str();
  app.add_option("--color", color, "colour images: luma (0.299 R + 0.587 G + 0.114 B) or refuse")
      ->check(CLI::IsMember({"luma", "refuse"}))
      ->capture_default_str();
  app.add_option("--bit-depth", o.bit_depth, "significant bits per sample (0: from the files)")
      ->check(CLI::Range(0, 16))
      ->capture_default_str();
  ProcamCalibrationOptions& c = o.calibration;
  app.add_option("--translation-unit", c.translation_unit, "unit of the calibration's T: mm, cm or m")
      ->check(CLI::IsMember({"mm", "cm", "m"}))
      ->capture_default_str();
  app.add_option("--rt-direction", c.rt_direction,
                 "camera-to-projector (x_proj = R x_cam + T, cv::stereoCalibrate with the camera first) or "
                 "projector-to-camera")
      ->check(CLI::IsMember({"camera-to-projector", "projector-to-camera"}))
      ->capture_default_str();
  app.add_option("--cam-int-key", c.keys.camera_matrix, "calibration key of the camera K")->capture_default_str();
  app.add_option("--cam-dist-key", c.keys.camera_distortion, "key of the camera distortion")->capture_default_str();
  app.add_option("--proj-int-key", c.keys.projector_matrix, "key of the projector K")->capture_default_str();
  app.add_option("--proj-dist-key", c.keys.projector_distortion, "key of the projector distortion")
      ->capture_default_str();
  app.add_option("--rotation-key", c.keys.rotation, "key of R (the default also accepts \"roration\")")
      ->capture_default_str();
  app.add_option("--translation-key", c.keys.translation, "key of T")->capture_default_str();
  app.add_option("--deflate", o.writer.deflate_level, "deflate level of the stack, 0..9")
      ->check(CLI::Range(0, 9))
      ->capture_default_str();

  return tool.Run(argc, argv, [&] {
    o.kind = kind == "subject" ? CaptureKind::kSubject : CaptureKind::kCalibrationTarget;
    ColorToGreyFromString(color, &o.color);
    if (!world_from_camera.empty()) {
      Eigen::Matrix4d m;
      for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = world_from_camera[std::size_t(i)];
      std::string why;
      if (!Rigid3d::FromMatrix(m, &o.nominal_world_from_camera, &why)) {
        throw InputError("--world-from-camera: not a rigid transform: " + why);
      }
    }
    const ImportSummary summary = RunImport(o);
    std::cout << summary.out_path << ": " << summary.BriefReport();
    cli::RunSummary& run = tool.summary();
    run.RecordProvenance(summary.provenance);
    run.AddOutput("capture", summary.out_path);
    run.AddStageSeconds("read_and_write_frames", summary.read_seconds);
    run.AddStageSeconds("import", summary.total_seconds);
    run.figures() = {{"frames", summary.num_frames}, {"width_px", summary.width}, {"height_px", summary.height},
                     {"bit_depth", summary.bit_depth}, {"source_channels", summary.source_channels},
                     {"image_format", summary.image_format}, {"first_image", summary.first_image},
                     {"last_image", summary.last_image}, {"sequence_kind", summary.sequence_kind},
                     {"projector_width_px", summary.projector_width}, {"projector_height_px", summary.projector_height},
                     {"coded_axes", summary.coded_axes}, {"texture_source", summary.texture_source},
                     {"texture_channels", summary.texture_channels}, {"rotation_key", summary.rotation_key},
                     {"baseline_mm", summary.baseline_mm}, {"created_utc", summary.created_utc},
                     {"created_utc_given", summary.created_utc_given}, {"bundle_bytes", summary.bundle_bytes},
                     {"stack_logical_bytes", summary.storage.logical_bytes},
                     {"stack_stored_bytes", summary.storage.stored_bytes}};
    return 0;
  });
}
