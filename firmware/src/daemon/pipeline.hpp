// SPDX-License-Identifier: Apache-2.0
#pragma once
// The work of one scan, step by step (job_store.hpp names the steps and their files): capture into
// the spool, then reconstruction, cleaning, the head frame and fusion with the body template, the
// preset masks on the face, the LOD set with its thumbnails, and the verified export to the stick.
// Each step reads the files of the one before from the job's folder and writes its own atomically,
// so that a step can be run again after a crash or a kill with the same result.

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "booth/config/booth_config.hpp"
#include "booth/device/depth_source.hpp"
#include "booth/device/storage.hpp"
#include "booth/ui/indicators.hpp"
#include "booth/ui/renderer.hpp"
#include "job_store.hpp"

namespace booth::core {
struct DepthImage;
struct ReconSettings;
class Reconstructor;
}  // namespace booth::core

namespace booth::firmware {

class LiveReconstruction;  // live_recon.hpp

// Copies a camera's frame into the reconstruction's input, reusing `image`'s buffers (no
// allocation once they have the frame's size); with the source's colour camera given, the
// frame's colour image when it came with one (DepthFrame::colour_status kPaired), else none.
void to_depth_image(const device::DepthFrame& frame, core::DepthImage& image,
                    const device::ColourCamera* colour = nullptr);

// The booth's [recon] settings into the reconstruction's: the voxel size (recon.voxel_mm), the
// volume's resolution (recon.volume_m / recon.voxel_mm, rounded), the subject crop (a vertical
// cylinder of radius recon.crop_radius_m about the turntable axis, between the depths
// recon.crop_near_m and recon.crop_far_m) and the threads. The rest of `out` (memory budget,
// workers, tracking) is left as it is. boothd and `booth reconstruct` both take their settings
// through this.
void apply_recon_config(const config::ReconSettings& recon, core::ReconSettings& out);

// A step failed for a reason the LEDs show (code) and the log explains (what()).
class PipelineError : public std::runtime_error {
 public:
  PipelineError(ui::ErrorCode code, const std::string& what)
      : std::runtime_error(what), code_(code) {}
  [[nodiscard]] ui::ErrorCode code() const { return code_; }

 private:
  ui::ErrorCode code_;
};

// The button cancelled the step.
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled by the button") {}
};

// (stage name, fraction 0..1 of the whole job's processing)
using Progress = std::function<void(std::string_view, double)>;

struct CaptureResult {
  std::int64_t frames = 0;
  std::string source;  // the device URI or the recording
  // The camera's up from its accelerometer (DepthSourceInfo::up, read at the end of the capture):
  // for JobState::up. nullopt when the source has none (OpenNI2, .oni recordings).
  std::optional<std::array<double, 3>> up;
};

// What the capture knows of the camera beyond its stream: the hotplug watch's view and the USB
// reset (device/camera_watch.hpp). Both optional.
struct CaptureCamera {
  const std::atomic<bool>* present = nullptr;  // null: not watched; false: unplugged
  std::function<bool()> reset;                 // empty: no reset; true: the reset went through
  // Called with every frame the capture takes, on the capture's thread (the attached display's
  // live preview); empty: none. Must return quickly: the camera does not wait.
  std::function<void(const device::DepthFrame&)> preview;
};

// Captures one turn into `out_oni` (atomically: nothing at that path until it is whole). With a
// `replay` recording, the recording is the capture: it is checked frame by frame through the same
// DepthSource the camera uses and copied. A live stream silent for camera.frame_timeout_ms is
// waited for again camera.restarts times, then the camera's USB device is reset (camera.reset)
// and waited for once more; a stream still silent, or a camera the watch reports unplugged, is
// "camera lost". Throws PipelineError (kNoCamera: no camera, a recording that cannot be read, or
// the camera lost: the frames so far are kept beside the job as capture.partial.oni) or Cancelled.
// Every frame read is also offered to `live` (null: none), without waiting for it.
CaptureResult capture(const config::BoothConfig& config, const std::filesystem::path& replay,
                      const std::filesystem::path& out_oni, const std::atomic<bool>& cancel,
                      const Progress& progress, const CaptureCamera& camera = {},
                      LiveReconstruction* live = nullptr);

// The frame buffers of the reconstruction beside the capture (live_recon.hpp) take at most this,
// and at most what the memory budget leaves beside the reconstruction's volume, and no more
// than the capture's frames: 48 MiB is 1.6 s at 640x480 and 30 fps, and a whole 12 s turn at
// 320x240. A reconstruction slower than the camera falls that far behind before the rest waits
// for the end of the capture.
inline constexpr std::size_t kLiveQueueMaxBytes = std::size_t{48} << 20;

// The recording's frames integrated into `recon`, in order, with progress as the reconstruct
// step's. With `live` (the hashes of the frames the reconstruction beside the capture integrated,
// in order: live_recon.hpp), the recording's frames are matched against those in order, those
// before the last match are left out (integrated already, or missed by the capture loop though
// the recorder kept them), and only the frames after it are integrated. Returns false when the
// recording does not hold all of `live` in that order (what was integrated then is not to be
// trusted: start over). Throws PipelineError (a damaged recording) or Cancelled.
bool integrate_recording(device::DepthSource& source, core::Reconstructor& recon,
                         const std::vector<std::uint64_t>* live, const std::atomic<bool>& cancel,
                         const Progress& progress);

// How many frame buffers the reconstruction beside the capture gets (see kLiveQueueMaxBytes);
// 0 when not even two fit: then there is none.
[[nodiscard]] std::size_t live_queue_frames(const config::BoothConfig& config);

// The reconstruction beside the capture for a scan with these settings, or null when
// live_queue_frames is 0. Throws core::MemoryBudgetError when the settings' volume does not fit
// the budget.
[[nodiscard]] std::unique_ptr<LiveReconstruction> start_live_reconstruction(
    const config::BoothConfig& config);

// What a scan will need of the memory budget, known before it starts. The stages run one after
// the other and each checks its own working set against the whole budget (memory.budget_mb), so a
// scan needs the largest of them: the reconstruction (its volume, brick mask and frame maps, from
// the recon and camera settings: core::Reconstructor::memory_bytes) and the LOD set's simplifier
// on the avatar (the head at pipeline.head_faces plus the body template's faces:
// core::working_set_bytes); the reconstruction's share includes the frame buffers it has beside
// the capture (live_queue_frames). The cleaning's simplifier works on the raw reconstruction, whose
// size is known only once it is made; it checks the budget when it runs.
struct MemoryNeed {
  std::size_t recon_bytes = 0;
  std::size_t lod_bytes = 0;
  std::size_t avatar_faces = 0;  // head_faces + the body template's
  int width = 0;                 // the frame size the reconstruction was sized for
  int height = 0;
  int volume_resolution = 0;
  [[nodiscard]] std::size_t peak() const { return std::max(recon_bytes, lod_bytes); }
};

// Loads the body template to count its faces. Throws what config::load_body_template and
// core::load_template throw for an unreadable template.
[[nodiscard]] MemoryNeed memory_need(const config::BoothConfig& config);

// Runs the step that follows `state.done` in the job's folder, and returns the step it finished.
// The head frame (the fuse step) takes `state.up` as its up hint when the job has one, else camera
// -y; frame.json records which ("up_source") and the up it found in the reconstruction's frame
// ("camera_up"). `renderer` (null: none could be opened) draws the set's thumbnails and contact
// sheet. `live` (null: none) is the reconstruction that ran beside this job's capture: the
// reconstruct step takes it over (LiveReconstruction::finish) and integrates only the recording's
// frames it did not reach. Precondition: kCaptured <= state.done < kBuilt. Throws PipelineError or
// Cancelled.
Step run_next_step(const JobState& state, const std::filesystem::path& job_dir,
                   const config::BoothConfig& config, const std::atomic<bool>& cancel,
                   const Progress& progress, ui::Renderer* renderer,
                   LiveReconstruction* live = nullptr);

struct ExportResult {
  std::filesystem::path library;  // <stick>/<library folder>
  std::filesystem::path set;      // <library>/<job id>
  std::uint64_t bytes = 0;
};

// What a failed write in the spool, with this errno, means at the booth: kSpoolFull for ENOSPC or
// EDQUOT (the job waits for room; it is not the scan's fault), else kInternal.
[[nodiscard]] ui::ErrorCode spool_failure(int error_number);

// Copies the job's LOD set to the stick's library (core::add_set_beneath: every access beneath
// the stick's root by descriptor, never following a link; every file under a temporary name,
// fsynced, renamed, the folder fsynced, read back and compared with the manifest's SHA-256;
// index.json replaced the same way). Throws PipelineError: kStickMissing (no stick), kStickFull
// (not enough room), kStickRemoved (the stick went away or failed mid-write), kStickUnusable
// (read-only, a damaged file system, or in the booth's folder something the booth did not make:
// a link, a garbage index.json, a folder holding another set). The spool is never changed.
ExportResult export_set(const std::filesystem::path& set_dir, const device::StickOptions& stick,
                        const std::string& library_folder);

}  // namespace booth::firmware
