#include "polescan/import/import.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <memory>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>
#include <tbb/parallel_pipeline.h>

#include "polescan/import/import_options_json.h"
#include "polescan/util/error.h"
#include "polescan/util/time.h"
#include "polescan/util/timer.h"

namespace polescan {

namespace fs = std::filesystem;

bool ImportOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (image_dir.empty()) return fail("the image folder is not given");
  if (sequence_path.empty()) return fail("the sequence description (--sequence) is not given");
  if (calibration_path.empty()) return fail("the calibration (--calibration) is not given");
  if (out_path.empty()) return fail("the output bundle (--out) is not given");
  if (session_id.empty()) return fail("--session-id must not be empty");
  if (rig_id.empty()) return fail("--rig-id must not be empty");
  if (pole_id.empty() || pole_id.find('/') != std::string::npos) return fail("--pole-id must be non-empty, without '/'");
  if (rangefinder_id.empty() || rangefinder_id.find('/') != std::string::npos || rangefinder_id == ".") {
    return fail("--rangefinder-id must be non-empty, without '/'");
  }
  if (!IsUtcIso8601(created_utc)) {
    return fail("--created-utc \"" + created_utc + "\" is not ISO 8601 UTC (YYYY-MM-DDTHH:MM:SS[.fff]Z)");
  }
  if (!(std::isfinite(frame_period_s) && frame_period_s > 0)) return fail("--frame-period-s must be > 0");
  if (!(std::isfinite(exposure_s) && exposure_s > 0 && exposure_s <= frame_period_s)) {
    return fail("--exposure-s must be > 0 and not longer than the frame period");
  }
  if (bit_depth != 0 && !(bit_depth >= 8 && bit_depth <= 16)) return fail("--bit-depth must be 0 (from the files) or 8..16");
  Rigid3d checked;
  std::string rigid_why;
  if (!Rigid3d::FromMatrix(nominal_world_from_camera.ToMatrix(), &checked, &rigid_why)) {
    return fail("--world-from-camera is not a rigid transform: " + rigid_why);
  }
  std::string sub;
  if (!calibration.Check(&sub)) return fail(sub);
  if (!writer.Check(&sub)) return fail(sub);
  return true;
}

std::string ImportSummary::BriefReport() const {
  std::string text = fmt::format(
      "{} frames {} x {} {}-bit {} ({} .. {}, {}), {}, projector {} x {} coding {}\n", num_frames, width, height,
      bit_depth, source_channels >= 3 ? "colour converted to grey" : "grey", first_image, last_image, image_format,
      sequence_kind, projector_width, projector_height, coded_axes);
  text += fmt::format("calibration: baseline {:.1f} mm, R from \"{}\"; texture: {} ({} channel{})\n", baseline_mm,
                      rotation_key, texture_source, texture_channels, texture_channels == 1 ? "" : "s");
  const double ratio = storage.stored_bytes ? double(storage.logical_bytes) / double(storage.stored_bytes) : 0;
  text += fmt::format("created_utc {}{}\n", created_utc, created_utc_given ? "" : " (not given: capture time unknown)");
  text += fmt::format("bundle {:.1f} MB (stack {:.1f} MB stored in {:.1f} MB, {:.2f}x), {:.2f} s ({:.2f} s reading and writing frames)\n",
                      bundle_bytes / 1e6, storage.logical_bytes / 1e6, storage.stored_bytes / 1e6, ratio, total_seconds,
                      read_seconds);
  return text;
}

namespace {

std::string Join(const std::string& folder, const std::string& name) { return (fs::path(folder) / name).string(); }

// One frame in the read pipeline: read in parallel, written in order; an
// error is kept with its frame so the first failing frame is the one reported.
struct FrameJob {
  int frame = 0;
  LoadedImage image;
  std::exception_ptr error;
};

bool AllDigits(const std::string& text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

template <typename T>
void CheckSampleLimit(const Image<T>& image, int bit_depth, const std::string& path) {
  if (sizeof(T) == 1 || bit_depth >= 16) return;
  const T limit = T((1u << bit_depth) - 1);
  const auto it = std::max_element(image.data.begin(), image.data.end());
  if (it != image.data.end() && *it > limit) {
    const std::size_t i = std::size_t(it - image.data.begin());
    throw InputError::At(path, "", fmt::format("sample {} at pixel ({}, {}) is above {} for {}-bit samples", *it,
                                               i % std::size_t(image.width), i / std::size_t(image.width), limit,
                                               bit_depth));
  }
}

// The texture from a frame: the grey frame, or its colour when kept.
template <typename T>
Image<T> MaxOf(const Image<T>& a, const Image<T>& b) {
  Image<T> out = a;
  for (std::size_t i = 0; i < out.data.size(); ++i) out.data[i] = std::max(a.data[i], b.data[i]);
  return out;
}

void RefuseOverwritingInput(const std::string& out, const std::vector<std::string>& inputs) {
  std::error_code error;
  if (fs::is_directory(out, error)) throw InputError::At(out, "", "the output is a folder; give a file name (.h5)");
  if (!fs::exists(out, error)) return;
  for (const std::string& input : inputs) {
    if (fs::equivalent(out, input, error)) throw InputError::At(out, "", "the output would overwrite an input file");
  }
}

// The frame files in frame order: the description's list, or the folder's
// image files (matching --pattern); as many as the sequence has frames.
std::vector<std::string> FrameFileNames(const ImportOptions& options, const ImportSequence& described) {
  const std::string& dir = options.image_dir;
  const int num_frames = described.sequence.num_frames();
  std::vector<std::string> names;
  if (!described.images.empty()) {
    if (!options.pattern.empty()) {
      throw InputError::At(options.sequence_path, "images",
                           "the description lists the images, so --pattern \"" + options.pattern + "\" has no use; give one of them");
    }
    std::error_code error;
    if (!fs::is_directory(dir, error)) throw InputError::At(dir, "", "image folder does not exist");
    for (std::size_t i = 0; i < described.images.size(); ++i) {
      if (!fs::is_regular_file(Join(dir, described.images[i]), error)) {
        throw InputError::At(options.sequence_path, "images[" + std::to_string(i) + "]",
                             Join(dir, described.images[i]) + " does not exist");
      }
    }
    names = described.images;
  } else {
    names = ListImageFiles(dir, options.pattern);
    if (int(names.size()) != num_frames) {
      const std::string which = options.pattern.empty() ? "image files" : "image files matching \"" + options.pattern + "\"";
      throw InputError::At(dir, "", fmt::format("found {} {}, the sequence {} expects {}", names.size(), which,
                                                options.sequence_path, num_frames));
    }
  }
  return names;
}

// The frames' headers, which must agree in size and sample type before any
// pixel is read, and the bit depth the bundle records.
struct FrameHeaders {
  std::vector<ImageHeader> headers;
  int bit_depth = 0;
};

FrameHeaders ReadFrameHeaders(const ImportOptions& options, const std::vector<std::string>& names) {
  const std::string& dir = options.image_dir;
  FrameHeaders out;
  std::vector<ImageHeader>& headers = out.headers;
  for (const std::string& name : names) headers.push_back(ReadImageHeader(Join(dir, name)));
  const ImageHeader& first = headers.front();
  for (std::size_t i = 1; i < headers.size(); ++i) {
    const ImageHeader& h = headers[i];
    const std::string path = Join(dir, names[i]);
    if (h.width != first.width || h.height != first.height) {
      throw InputError::At(path, "", fmt::format("{} x {} pixels, expected {} x {} like {}", h.width, h.height,
                                                 first.width, first.height, names[0]));
    }
    if (h.sample_bits != first.sample_bits || h.significant_bits != first.significant_bits) {
      throw InputError::At(path, "", fmt::format("{}-bit samples, expected {}-bit like {}", h.significant_bits,
                                                 first.significant_bits, names[0]));
    }
  }
  if (first.width > kMaxImageSide || first.height > kMaxImageSide) {
    throw InputError::At(Join(dir, names[0]), "", fmt::format("{} x {} pixels exceeds the bundle's limit of {} per side",
                                                             first.width, first.height, kMaxImageSide));
  }
  int bit_depth = first.significant_bits;
  if (options.bit_depth != 0) {
    const bool fits = first.sample_bits == 8 ? options.bit_depth == 8 : options.bit_depth >= 9;
    if (!fits) {
      throw InputError::At(Join(dir, names[0]), "", fmt::format("--bit-depth {} does not fit {}-bit samples (8-bit images "
                                                                "are 8; 16-bit images 9..16)",
                                                                options.bit_depth, first.sample_bits));
    }
    bit_depth = options.bit_depth;
  }
  out.bit_depth = bit_depth;
  return out;
}

// Where the texture comes from: a frame as is, the maximum of a plain and
// inverse pair, or a file.
struct TextureChoice {
  int frame = -1;          // a frame used as is
  int pair[2] = {-1, -1};  // or the maximum of a plain / inverse pair
  std::string file;
  std::string source;
  int channels = 1;
};

TextureChoice ChooseTexture(const ImportOptions& options, const PatternSequence& sequence,
                            const std::vector<std::string>& names, const std::vector<ImageHeader>& headers) {
  const int num_frames = sequence.num_frames();
  const ImageHeader& first = headers.front();
  TextureChoice texture;
  int& texture_frame = texture.frame;
  int* texture_pair = texture.pair;
  std::string& texture_file = texture.file;
  std::string& texture_source = texture.source;
  int& texture_channels = texture.channels;
  if (options.texture.empty()) {
    texture_frame = sequence.FindRole(FrameRole::kWhite);
    if (texture_frame >= 0) {
      texture_source = fmt::format("frame {} (white, {})", texture_frame, names[std::size_t(texture_frame)]);
    } else {
      // Validation guarantees inverses when there is no white frame.
      for (int f = 0; f < num_frames && texture_pair[0] < 0; ++f) {
        const FrameSpec& s = sequence.frames[std::size_t(f)];
        if ((s.role == FrameRole::kGrayCode || s.role == FrameRole::kBinaryCode) && !s.inverse) {
          const int inverse = sequence.FindCodeFrame(s.axis, s.bit, true);
          if (inverse >= 0) {
            texture_pair[0] = f;
            texture_pair[1] = inverse;
          }
        }
      }
      if (texture_pair[0] < 0) throw InternalError("import: no white frame and no inverse pair for the texture");
      texture_source = fmt::format("maximum of frames {} and {} (no white frame)", texture_pair[0], texture_pair[1]);
    }
  } else if (AllDigits(options.texture)) {
    texture_frame = options.texture.size() > 5 ? num_frames : std::stoi(options.texture);
    if (texture_frame >= num_frames) {
      throw InputError(fmt::format("--texture: frame {} is outside 0..{}", options.texture, num_frames - 1));
    }
    texture_source = fmt::format("frame {} ({})", texture_frame, names[std::size_t(texture_frame)]);
  } else {
    texture_file = options.texture;
    const ImageHeader h = ReadImageHeader(texture_file);
    if (h.width != first.width || h.height != first.height || h.sample_bits != first.sample_bits) {
      throw InputError::At(texture_file, "", fmt::format("texture is {} x {} {}-bit, the frames are {} x {} {}-bit",
                                                         h.width, h.height, h.sample_bits, first.width, first.height,
                                                         first.sample_bits));
    }
    texture_channels = h.channels >= 3 ? 3 : 1;
    texture_source = "file " + texture_file;
  }
  if (texture_frame >= 0) texture_channels = headers[std::size_t(texture_frame)].channels >= 3 ? 3 : 1;
  return texture;
}

Provenance ImportProvenance(const ImportOptions& options, const std::vector<std::string>& names,
                            const std::string& texture_file, const std::string& subject_id) {
  const std::string& dir = options.image_dir;
  Provenance provenance = Provenance::ForTool("polescan-import");
  provenance.AddInput("sequence", options.sequence_path);
  provenance.AddInput("calibration", options.calibration_path);
  for (const std::string& name : names) provenance.AddInput("image", Join(dir, name));
  if (!texture_file.empty()) provenance.AddInput("texture", texture_file);
  ImportOptions recorded = options;
  recorded.image_dir = dir;
  recorded.subject_id = subject_id;
  provenance.options = ToJson(recorded);
  // Where the bundle goes does not change it (and must not: the same import
  // written to two paths gives the same bytes).
  provenance.options.erase("out_path");
  return provenance;
}

// The bundle's metadata: one pole with one rangefinder, the frames at the
// frame period, exposed mid-frame.
CaptureMetadata ImportMetadata(const ImportOptions& options, const ImportSequence& described,
                               const ProcamCalibration& calibration, const Provenance& provenance,
                               const std::string& subject_id, int bit_depth, int texture_channels) {
  const PatternSequence& sequence = described.sequence;
  const int num_frames = sequence.num_frames();
  CaptureMetadata metadata;
  metadata.header.created_utc = options.created_utc;
  metadata.header.writer = provenance.tool + " " + provenance.version + " (" + provenance.git_revision + ")";
  metadata.header.subject_id = subject_id;
  metadata.header.session_id = options.session_id;
  metadata.header.rig_id = options.rig_id;
  metadata.header.kind = options.kind;
  metadata.rig_description_json = "";  // an import has no rig description
  metadata.num_time_slots = 1;
  Pole pole;
  pole.id = options.pole_id;
  metadata.poles = {pole};
  metadata.provenance = provenance;
  RangefinderCapture rf;
  rf.id = options.rangefinder_id;
  rf.pole = options.pole_id;
  rf.time_slot = 0;
  rf.camera = calibration.camera;
  rf.bit_depth = bit_depth;
  rf.projector.kind = ProjectorKind::kProjector;
  const bool codes_u = sequence.Axis(PatternAxis::kU) != nullptr, codes_v = sequence.Axis(PatternAxis::kV) != nullptr;
  rf.projector.coded_axes = codes_u && codes_v ? CodedAxes::kUV : codes_u ? CodedAxes::kU : CodedAxes::kV;
  rf.projector.lens = calibration.projector;
  rf.camera_from_projector = calibration.camera_from_projector;
  rf.nominal_world_from_camera = options.nominal_world_from_camera;
  rf.sequence = sequence;
  for (int f = 0; f < num_frames; ++f) {
    rf.timestamps_s.push_back(f * options.frame_period_s + 0.5 * options.exposure_s);
    rf.exposure_s.push_back(options.exposure_s);
  }
  rf.texture_channels = texture_channels;
  metadata.rangefinders = {rf};
  return metadata;
}

// Reads the frames in parallel and writes them in frame order, then the
// texture; the texture from frames is assembled as they pass. Returns the
// seconds spent reading and writing frames.
double WriteFramesAndTexture(const ImportOptions& options, const std::vector<std::string>& names,
                             const ImageHeader& first, int bit_depth, const TextureChoice& texture,
                             CaptureWriter& writer) {
  const std::string& dir = options.image_dir;
  const int num_frames = int(names.size());
  const int texture_frame = texture.frame;
  const int* texture_pair = texture.pair;
  const std::string& texture_file = texture.file;
  const int texture_channels = texture.channels;
  const Stopwatch read_stopwatch;
  const bool eight_bit = first.sample_bits == 8;
  LoadedImage texture_image;
  LoadedImage pair_image;  // the first of the texture pair, kept until its partner arrives
  int next_frame = 0;
  const std::size_t threads = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
  tbb::parallel_pipeline(
      std::max<std::size_t>(2, 2 * threads),
      tbb::make_filter<void, std::shared_ptr<FrameJob>>(
          tbb::filter_mode::serial_in_order,
          [&](tbb::flow_control& control) -> std::shared_ptr<FrameJob> {
            if (next_frame >= num_frames) {
              control.stop();
              return nullptr;
            }
            auto job = std::make_shared<FrameJob>();
            job->frame = next_frame++;
            return job;
          }) &
          tbb::make_filter<std::shared_ptr<FrameJob>, std::shared_ptr<FrameJob>>(
              tbb::filter_mode::parallel,
              [&](std::shared_ptr<FrameJob> job) {
                const std::string path = Join(dir, names[std::size_t(job->frame)]);
                try {
                  job->image = ReadImageFile(path, options.color, job->frame == texture_frame && texture_channels == 3);
                  const ImageHeader& h = job->image.header;
                  if (h.width != first.width || h.height != first.height || h.sample_bits != first.sample_bits) {
                    throw InputError::At(path, "", "changed while it was read");
                  }
                  if (eight_bit) CheckSampleLimit(job->image.grey8, bit_depth, path);
                  else CheckSampleLimit(job->image.grey16, bit_depth, path);
                } catch (...) {
                  job->error = std::current_exception();
                }
                return job;
              }) &
          tbb::make_filter<std::shared_ptr<FrameJob>, void>(
              tbb::filter_mode::serial_in_order, [&](std::shared_ptr<FrameJob> job) {
                if (job->error) std::rethrow_exception(job->error);
                LoadedImage& image = job->image;
                if (eight_bit) writer.WriteFrame(0, job->frame, image.grey8);
                else writer.WriteFrame(0, job->frame, image.grey16);
                if (job->frame == texture_frame) texture_image = std::move(image);
                if (job->frame == texture_pair[0]) pair_image = std::move(image);
                if (job->frame == texture_pair[1]) {
                  texture_image.grey8 = eight_bit ? MaxOf(pair_image.grey8, image.grey8) : ImageU8();
                  texture_image.grey16 = eight_bit ? ImageU16() : MaxOf(pair_image.grey16, image.grey16);
                  pair_image = LoadedImage();
                }
                spdlog::debug("frame {}: {}", job->frame, names[std::size_t(job->frame)]);
              }));
  const double read_seconds = read_stopwatch.Seconds();

  if (!texture_file.empty()) {
    // A colour texture stays colour; --color only concerns the frames.
    texture_image = ReadImageFile(texture_file, ColorToGrey::kLuma, texture_channels == 3);
    if (eight_bit) CheckSampleLimit(texture_image.grey8, bit_depth, texture_file);
    else CheckSampleLimit(texture_image.grey16, bit_depth, texture_file);
  }
  if (eight_bit) writer.WriteTexture(0, texture_channels == 3 ? texture_image.rgb8 : texture_image.grey8);
  else writer.WriteTexture(0, texture_channels == 3 ? texture_image.rgb16 : texture_image.grey16);
  return read_seconds;
}

}  // namespace

ImportSummary RunImport(const ImportOptions& options) {
  const Stopwatch stopwatch;
  std::string why;
  if (!options.Check(&why)) throw InputError("import: " + why);
  const std::string& dir = options.image_dir;

  const ImportSequence described = LoadImportSequence(options.sequence_path);  // what was projected
  const std::vector<std::string> names = FrameFileNames(options, described);
  const FrameHeaders frame_headers = ReadFrameHeaders(options, names);
  const ImageHeader& first = frame_headers.headers.front();
  const int bit_depth = frame_headers.bit_depth;

  ProcamCalibration calibration = LoadProcamCalibration(options.calibration_path, options.calibration);
  calibration.camera.width = first.width;
  calibration.camera.height = first.height;
  calibration.projector.width = described.projector_width;
  calibration.projector.height = described.projector_height;
  const TextureChoice texture = ChooseTexture(options, described.sequence, names, frame_headers.headers);

  const std::string subject_id = options.subject_id.empty() ? fs::path(options.out_path).stem().string() : options.subject_id;
  const Provenance provenance = ImportProvenance(options, names, texture.file, subject_id);
  const CaptureMetadata metadata =
      ImportMetadata(options, described, calibration, provenance, subject_id, bit_depth, texture.channels);
  const RangefinderCapture& rf = metadata.rangefinders.front();
  RefuseOverwritingInput(options.out_path, [&] {
    std::vector<std::string> inputs = {options.sequence_path, options.calibration_path};
    for (const std::string& name : names) inputs.push_back(Join(dir, name));
    if (!texture.file.empty()) inputs.push_back(texture.file);
    return inputs;
  }());

  CaptureWriter writer(options.out_path, metadata, options.writer);
  const double read_seconds = WriteFramesAndTexture(options, names, first, bit_depth, texture, writer);
  writer.Commit();

  ImportSummary summary;
  summary.provenance = provenance;
  summary.out_path = options.out_path;
  summary.num_frames = described.sequence.num_frames();
  summary.width = first.width;
  summary.height = first.height;
  summary.bit_depth = bit_depth;
  summary.source_channels = first.channels;
  summary.image_format = first.format;
  summary.first_image = names.front();
  summary.last_image = names.back();
  summary.sequence_kind = described.preset.empty() ? "sequence as described" : "preset " + described.preset;
  summary.projector_width = described.projector_width;
  summary.projector_height = described.projector_height;
  summary.coded_axes = ToString(rf.projector.coded_axes);
  summary.texture_source = texture.source;
  summary.texture_channels = texture.channels;
  summary.rotation_key = calibration.rotation_key;
  summary.baseline_mm = calibration.camera_from_projector.translation.norm();
  summary.created_utc = options.created_utc;
  summary.created_utc_given = options.created_utc != kUnknownCaptureTime;
  {
    const CaptureReader reader(options.out_path);
    summary.bundle_bytes = reader.file_size();
    summary.storage = reader.stack_storage(0);
  }
  summary.read_seconds = read_seconds;
  summary.total_seconds = stopwatch.Seconds();
  return summary;
}

}  // namespace polescan
