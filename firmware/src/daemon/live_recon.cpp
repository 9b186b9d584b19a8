// SPDX-License-Identifier: Apache-2.0
// The reconstruction beside the capture: see live_recon.hpp.

#include "live_recon.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <exception>
#include <functional>
#include <string_view>
#include <utility>

#include "pipeline.hpp"

namespace booth::firmware {

std::uint64_t frame_hash(const std::vector<std::uint16_t>& depth_mm) {
  const std::string_view bytes(reinterpret_cast<const char*>(depth_mm.data()),
                               depth_mm.size() * sizeof(std::uint16_t));
  return static_cast<std::uint64_t>(std::hash<std::string_view>{}(bytes)) ^
         (static_cast<std::uint64_t>(depth_mm.size()) << 1);
}

std::size_t LiveReconstruction::buffer_bytes(std::size_t queue_frames, int width, int height,
                                             bool colour) {
  // A queued frame's depth, and its colour image (RGB888 of the same size) when it has one.
  const std::size_t pixel = sizeof(std::uint16_t) + (colour ? 3 : 0);
  return queue_frames * static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * pixel;
}

LiveReconstruction::LiveReconstruction(const core::ReconSettings& settings,
                                       std::size_t queue_frames, int width, int height) {
  out_.recon = std::make_unique<core::Reconstructor>(settings);
  free_.resize(std::max<std::size_t>(queue_frames, 1));
  for (core::DepthImage& img : free_) {
    img.depth_mm.reserve(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  }
  thread_ = std::thread([this] { run(); });
}

LiveReconstruction::~LiveReconstruction() {
  {
    const std::lock_guard<std::mutex> lock(m_);
    stop_ = true;
    closed_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void LiveReconstruction::offer(const device::DepthFrame& frame,
                               const std::optional<device::ColourCamera>& colour) {
  core::DepthImage buffer;
  {
    const std::lock_guard<std::mutex> lock(m_);
    if (closed_) return;
    ++out_.offered;
    if (free_.empty()) {
      closed_ = true;
      out_.fell_behind = true;
      spdlog::info(
          "live reconstruction: fell behind at frame {} ({} integrated); the rest comes from the "
          "recording after the capture",
          out_.offered, out_.hashes.size());
      return;
    }
    buffer = std::move(free_.back());
    free_.pop_back();
  }
  // Outside the lock: the thread integrates meanwhile.
  to_depth_image(frame, buffer, colour ? &*colour : nullptr);
  {
    const std::lock_guard<std::mutex> lock(m_);
    queued_.push_back(std::move(buffer));
  }
  wake_.notify_one();
}

void LiveReconstruction::run() {
  for (;;) {
    core::DepthImage img;
    {
      std::unique_lock<std::mutex> lock(m_);
      wake_.wait(lock, [&] { return stop_ || !queued_.empty(); });
      if (stop_) return;
      img = std::move(queued_.front());
      queued_.pop_front();
      busy_ = true;
    }
    std::string error;
    try {
      (void)out_.recon->add_frame(img);
    } catch (const std::exception& e) {
      error = e.what();
    }
    const std::uint64_t h = frame_hash(img.depth_mm);
    {
      const std::lock_guard<std::mutex> lock(m_);
      busy_ = false;
      if (error.empty()) {
        out_.hashes.push_back(h);
      } else {
        out_.error = error;
        closed_ = true;
        queued_.clear();
      }
      free_.push_back(std::move(img));
    }
    idle_.notify_all();
    if (!error.empty()) return;
  }
}

LiveReconstruction::Handover LiveReconstruction::finish(
    const std::atomic<bool>& cancel, const std::function<void(std::int64_t)>& integrated) {
  bool cancelled = false;
  {
    std::unique_lock<std::mutex> lock(m_);
    closed_ = true;
    std::size_t told = out_.hashes.size() / 10;
    while (!((queued_.empty() && !busy_) || !out_.error.empty())) {
      if (cancel) {
        cancelled = true;
        break;
      }
      idle_.wait_for(lock, std::chrono::milliseconds(50));
      const std::size_t n = out_.hashes.size();
      if (integrated && n / 10 != told) {
        told = n / 10;
        lock.unlock();
        integrated(static_cast<std::int64_t>(n));
        lock.lock();
      }
    }
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  Handover h = std::move(out_);
  if (cancelled) h.error = "cancelled";
  if (!h.error.empty() || h.hashes.empty()) h.recon.reset();
  return h;
}

}  // namespace booth::firmware
