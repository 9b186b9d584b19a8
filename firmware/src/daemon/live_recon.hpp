// SPDX-License-Identifier: Apache-2.0
#pragma once
// The reconstruction while the person turns. A live camera delivers 30 frames a second for the
// whole capture (camera.capture_seconds) and the capture loop has little to do meanwhile, so the
// frames it reads are also handed to a reconstruction running beside it; after the capture the
// reconstruct step only integrates what the live one did not reach and extracts the surface.
//
// The recording stays the truth. The capture loop never waits for the reconstruction: a frame
// that finds no free buffer (the reconstruction fell behind: a slower board, a loaded machine, an
// unpaced replay) ends the live part, and the reconstruct step goes on with the recording's frames
// after the last one integrated, found by content (the hashes of the integrated frames matched in
// order against the recording). A frame the capture loop missed but the recorder kept is then
// simply one frame fewer in the volume, as with any dropped frame. When the recording does not
// hold the integrated frames in that order, or the live part failed, the step starts over from
// the recording alone (the same path a job resumed after a crash takes: nothing of this survives
// the process).

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "booth/core/recon.hpp"
#include "booth/device/depth_source.hpp"

namespace booth::firmware {

// A hash of a frame's depth values (what the recording is matched by).
[[nodiscard]] std::uint64_t frame_hash(const std::vector<std::uint16_t>& depth_mm);

class LiveReconstruction {
 public:
  // What the reconstruct step takes over. `recon` is null when nothing was integrated or the
  // live part failed (`error` says why).
  struct Handover {
    std::unique_ptr<core::Reconstructor> recon;
    std::vector<std::uint64_t> hashes;  // of the integrated frames, in order
    std::int64_t offered = 0;           // frames the capture loop offered
    bool fell_behind = false;           // a frame found no free buffer
    std::string error;
  };

  // Starts the reconstruction thread with `queue_frames` buffers (>= 1) of width x height.
  // Throws core::MemoryBudgetError (the settings' budget) and what core::Reconstructor throws.
  LiveReconstruction(const core::ReconSettings& settings, std::size_t queue_frames, int width,
                     int height);
  ~LiveReconstruction();  // stops the thread; what it integrated is dropped
  LiveReconstruction(const LiveReconstruction&) = delete;
  LiveReconstruction& operator=(const LiveReconstruction&) = delete;

  // From the capture loop: copies the frame (with its colour image, given the source's colour
  // camera) into a free buffer for the reconstruction and returns at once. After the first frame
  // that found none, takes no more.
  void offer(const device::DepthFrame& frame,
             const std::optional<device::ColourCamera>& colour = std::nullopt);

  // After the capture: waits until every queued frame is integrated, stops the thread and hands
  // the reconstruction over. Once only. While it waits, `integrated` (may be empty) hears the
  // count of frames integrated so far at every tenth; once `cancel` is set it stops waiting and
  // hands over nothing (recon null, error "cancelled").
  [[nodiscard]] Handover finish(const std::atomic<bool>& cancel,
                                const std::function<void(std::int64_t)>& integrated = {});

  // The working memory beyond the reconstruction's own: the frame buffers (depth, and with
  // `colour` each frame's colour image of the same size).
  [[nodiscard]] static std::size_t buffer_bytes(std::size_t queue_frames, int width, int height,
                                                bool colour);

 private:
  void run();

  std::mutex m_;
  std::condition_variable wake_;  // the thread: a frame queued, or stop
  std::condition_variable idle_;  // finish(): the queue drained
  std::vector<core::DepthImage> free_;
  std::deque<core::DepthImage> queued_;
  bool busy_ = false;  // the thread is integrating a frame
  bool stop_ = false;
  bool closed_ = false;  // no more frames are taken (fell behind, failed or finished)
  Handover out_;
  std::thread thread_;
};

}  // namespace booth::firmware
