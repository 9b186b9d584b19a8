// SPDX-License-Identifier: Apache-2.0
#include "daemon.hpp"

#include <malloc.h>
#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "body_choice.hpp"
#include "booth/core/lod_library.hpp"
#include "booth/device/camera_watch.hpp"
#include "booth/device/gpio.hpp"
#include "booth/device/notify.hpp"
#include "booth/device/storage.hpp"
#include "booth/storage/file_io.hpp"
#include "booth/ui/display.hpp"
#include "booth/ui/gestures.hpp"
#include "booth/ui/image.hpp"
#include "booth/ui/indicators.hpp"
#include "booth/ui/renderer.hpp"
#include "event_queue.hpp"
#include "job_store.hpp"
#include "live_recon.hpp"
#include "pipeline.hpp"
#include "states.hpp"

namespace booth::firmware {
namespace {

// After a job: the heap's free memory goes back to the system. A scan frees a few hundred MiB
// in pieces of every size on several threads (each with its own malloc arena); without this,
// glibc keeps some of it, and over a day of scans the resident memory creeps up (the 200-scan
// soak saw 4 MiB, tests/soak/run). malloc_trim releases the free pages of every arena.
void give_back_free_memory() {
  (void)malloc_trim(0);
}

// User plus system time of the whole process (every thread) so far.
double process_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  auto s = [](const timeval& t) { return double(t.tv_sec) + 1e-6 * double(t.tv_usec); };
  return s(u.ru_utime) + s(u.ru_stime);
}

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) {
  g_signal.store(sig);
}
// SIGUSR1: a short press of the button (remote start; the soak test's presses).
std::atomic<int> g_presses{0};
extern "C" void on_press_signal(int) {
  g_presses.fetch_add(1);
}

// A job is given up (kept in the spool, not retried) when a step fails on its kMaxStepFailures-th
// start or later (JobState::attempts counts the starts of the step under way, killed ones too), or
// is started more than kMaxStepStarts times: boothd killed (a crash, a power cut) in it each time.
// The second limit is higher: a booth at an event may lose its power twice in one step, but a
// step that crashes boothd would otherwise crash it again at every restart.
constexpr int kMaxStepFailures = 3;
constexpr int kMaxStepStarts = 5;

std::int64_t unix_now() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// ---------------------------------------------------------------------------------------------
// The daemon

class Daemon {
 public:
  explicit Daemon(const DaemonOptions& options);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;
  int run();

 private:
  // One row of the transition table: in `from`, on `event`, run `action`; it returns the next
  // state (one of the row's documented targets).
  using Action = State (Daemon::*)(const Event&);
  struct Row {
    State from;
    EventKind event;
    Action action;
    std::string_view targets;  // for the log and the README, e.g. "Capturing | Error"
  };
  static const std::vector<Row>& table();

  // actions
  State start_capture(const Event&);
  State captured(const Event&);
  State progress(const Event&);
  State processed(const Event&);
  State exported(const Event&);
  State failed(const Event&);
  State cancel(const Event&);
  State cancelled(const Event&);
  State resume(const Event&);
  State stick_changed(const Event&);
  State camera_changed(const Event&);
  State acknowledge(const Event&);
  State eject(const Event&);
  State choose_body(const Event&);
  void forget_stale_body_choice(Clock::time_point now);
  State stay(const Event&) { return state_; }
  State to_idle(const Event&) { return no_camera_or(State::kIdle); }

  State next_work(State otherwise);  // process or export what is waiting, else `otherwise`
  State start_processing(const std::string& job);
  State start_export(const std::string& job);
  State error(ui::ErrorCode code, const std::string& reason);
  void dispatch(const Event& e);
  void enter(State s);
  void run_worker(std::function<void()> task);
  void gpio_loop();
  void camera_script_loop(std::vector<device::CameraScriptEvent> events);
  State no_camera_or(State otherwise);
  void poll_stick();
  void update_leds();
  void open_display();
  void show_on_display(State s);
  void print_summary() const;
  [[nodiscard]] bool idle_and_finished() const;
  // The manifest of a set the export put at `set` on the stick, read beneath the stick's root.
  [[nodiscard]] core::LodManifest exported_manifest(const std::filesystem::path& set) const;

  DaemonOptions options_;
  const config::BoothConfig& cfg_;
  JobStore store_;
  device::StickOptions stick_options_;
  EventQueue<Event> queue_;

  State state_ = State::kIdle;
  Clock::time_point entered_ = Clock::now();
  Clock::time_point started_ = Clock::now();
  ui::IndicatorState indicator_;
  std::string error_reason_;

  std::unique_ptr<device::Buttons> buttons_;
  std::unique_ptr<device::Leds> leds_;
  std::unique_ptr<device::CameraWatch> camera_watch_;
  std::unique_ptr<ui::Renderer> renderer_;  // the render thread; null: no thumbnails
  std::unique_ptr<ui::Display> display_;    // the attached screen; null: none (display.enabled)
  std::filesystem::path last_set_;          // the set last exported: its contact sheet when Done
  device::ServiceNotifier notifier_;
  std::atomic<bool> camera_present_{true};
  MemoryNeed need_;
  bool need_known_ = false;
  bool stick_present_ = false;
  // Why the stick that is in refused the last export ("" when it took one or none was tried): a
  // job that waits for a stick then waits for another one.
  std::string stick_refusal_;

  std::deque<std::string> to_process_;
  std::deque<std::string> to_export_;
  std::string current_job_;
  std::atomic<bool> cancel_{false};
  std::atomic<bool> stopping_{false};
  std::atomic<bool> busy_{false};  // the worker runs a task
  std::thread worker_;
  std::thread gpio_thread_;
  std::thread camera_script_thread_;
  double script_end_s_ = 0.0;

  struct Timing {
    Clock::time_point captured, processed, exported;
    double captured_cpu_s = 0.0, exported_cpu_s = 0.0;  // the process's CPU time (all threads)
    std::string set;
  };
  std::map<std::string, Timing> timings_;
  // The reconstruction that ran beside a capture (live_recon.hpp), from the capture's worker to
  // the processing's.
  std::mutex live_m_;
  std::string live_job_;
  std::unique_ptr<LiveReconstruction> live_;
  std::vector<std::string> exported_jobs_;
  int jobs_failed_ = 0;
  BodyChoice body_choice_;  // the body for the next scan (gpio.body_button, pipeline.bodies)
};

const std::vector<Daemon::Row>& Daemon::table() {
  using S = State;
  using E = EventKind;
  static const std::vector<Row> rows = {
      {S::kIdle, E::kStart, &Daemon::resume, "Processing | Exporting | Idle | Error"},
      {S::kIdle, E::kPress, &Daemon::start_capture, "Capturing | Error"},
      {S::kIdle, E::kLongPress, &Daemon::eject, "Idle"},
      {S::kIdle, E::kBody, &Daemon::choose_body, "Idle"},
      {S::kIdle, E::kStickChanged, &Daemon::stick_changed, "Exporting | Idle"},
      {S::kIdle, E::kCameraChanged, &Daemon::camera_changed, "Idle | Error"},
      {S::kCapturing, E::kCaptured, &Daemon::captured, "Processing"},
      {S::kCapturing, E::kPress, &Daemon::cancel, "Capturing (until cancelled)"},
      {S::kCapturing, E::kCancelled, &Daemon::cancelled, "Idle | Processing | Exporting | Error"},
      {S::kCapturing, E::kFailed, &Daemon::failed, "Error"},
      {S::kProcessing, E::kProgress, &Daemon::progress, "Processing"},
      {S::kProcessing, E::kProcessed, &Daemon::processed, "Exporting | Processing | Error"},
      {S::kProcessing, E::kPress, &Daemon::cancel, "Processing (until cancelled)"},
      {S::kProcessing, E::kCancelled, &Daemon::cancelled, "Idle | Processing | Exporting | Error"},
      {S::kProcessing, E::kFailed, &Daemon::failed, "Error"},
      {S::kExporting, E::kExported, &Daemon::exported, "Done | Processing | Exporting"},
      {S::kExporting, E::kFailed, &Daemon::failed, "Error"},
      {S::kDone, E::kPress, &Daemon::start_capture, "Capturing | Error"},
      {S::kDone, E::kLongPress, &Daemon::eject, "Idle"},
      {S::kDone, E::kBody, &Daemon::choose_body, "Done"},
      {S::kDone, E::kStickChanged, &Daemon::stick_changed, "Idle | Exporting"},
      {S::kDone, E::kTimeout, &Daemon::to_idle, "Idle | Error"},
      {S::kError, E::kPress, &Daemon::acknowledge, "Idle | Processing | Exporting | Error"},
      {S::kError, E::kLongPress, &Daemon::eject, "Idle"},
      {S::kError, E::kStickChanged, &Daemon::stick_changed, "Exporting | Error"},
      {S::kError, E::kCameraChanged, &Daemon::camera_changed,
       "Error | Idle | Processing | Exporting"},
  };
  return rows;
}

Daemon::Daemon(const DaemonOptions& options)
    : options_(options),
      cfg_(options_.config),
      store_(cfg_.storage.spool),
      body_choice_(cfg_.pipeline) {
  stick_options_.media_root = options_.media.empty() ? cfg_.storage.media_root : options_.media;
  stick_options_.folder = !options_.media.empty();
  script_end_s_ = script_end_seconds(options_.gpio_script);
  try {
    renderer_ = std::make_unique<ui::Renderer>();
    spdlog::info("boothd: thumbnails through {}", renderer_->description());
  } catch (const ui::RenderError& e) {
    spdlog::warn("boothd: no renderer, sets get no thumbnails: {}", e.what());
  }
  open_display();
  try {
    need_ = memory_need(cfg_);
    need_known_ = true;
    spdlog::info(
        "boothd: memory budget {} MiB; a scan needs {} MiB (reconstruction {} MiB, LOD "
        "set {} MiB)",
        cfg_.memory.budget_mb, (need_.peak() + (1U << 20) - 1) >> 20,
        (need_.recon_bytes + (1U << 20) - 1) >> 20, (need_.lod_bytes + (1U << 20) - 1) >> 20);
  } catch (const std::exception& e) {
    spdlog::warn("boothd: cannot size a scan before it starts: {}", e.what());
  }
  // The slow parts of the start (EGL and llvmpipe, seconds under a sanitizer) are done: the
  // clocks of the --gpio-sim and --camera-sim scripts start together from here, so a scripted
  // press and a scripted unplug keep their order however long the start took.
  started_ = Clock::now();

  const bool sim_gpio = !options_.gpio_script.empty() || cfg_.gpio.backend == "sim";
  auto line = [&](const std::string& name) {
    device::GpioLine l;
    l.chip = cfg_.gpio.chip;
    l.active_low = cfg_.gpio.active_low;
    if (!name.empty() && name.find_first_not_of("0123456789") == std::string::npos) {
      l.offset = std::stoi(name);
    } else {
      l.name = name;
    }
    return l;
  };
  device::ButtonOptions bo;
  bo.lines = {line(cfg_.gpio.button)};
  if (!cfg_.gpio.body_button.empty()) bo.lines.push_back(line(cfg_.gpio.body_button));
  // check_booth_config allows only the names parse_gpio_bias knows.
  for (device::GpioLine& l : bo.lines) {
    l.bias = device::parse_gpio_bias(cfg_.gpio.button_bias).value_or(device::GpioBias::kAsIs);
  }
  bo.debounce = milliseconds(cfg_.gpio.debounce_ms);
  bo.script = options_.gpio_script;
  device::LedOptions lo;
  for (const auto& l : cfg_.gpio.leds) lo.lines.push_back(line(l));
  lo.count = ui::kLedCount;
  lo.log_path = options_.led_log.string();
  buttons_ = device::open_buttons(sim_gpio ? "sim" : "gpiod", bo);
  leds_ = device::open_leds(sim_gpio ? "sim" : "gpiod", lo);

  // A recording or the virtual Kinect is always "plugged in"; a USB camera is watched.
  // A --camera-sim script replaces the watch (tests: a camera that never arrives or goes away).
  const bool usb_camera = options_.replay.empty() && cfg_.camera.backend != "oni" &&
                          cfg_.camera.uri.rfind("booth-virtual-kinect", 0) != 0;
  std::vector<device::CameraScriptEvent> camera_script;
  if (!options_.camera_script.empty()) {
    camera_script = device::parse_camera_script(options_.camera_script);
    camera_watch_ = device::open_camera_watch("sim", true);
    while (!camera_script.empty() && camera_script.front().at.count() == 0) {
      device::sim_set_present(*camera_watch_, camera_script.front().present);
      camera_script.erase(camera_script.begin());
    }
  } else if (usb_camera) {
    camera_watch_ = device::open_camera_watch("libusb");
  }
  if (camera_watch_) {
    camera_present_ = camera_watch_->presence().present;
    if (!camera_present_) spdlog::warn("boothd: no depth camera is plugged in");
    camera_watch_->on_change([this](const device::CameraPresence& p) {
      camera_present_ = p.present;
      if (p.present) {
        spdlog::info("boothd: camera plugged in: {}", p.description);
      } else {
        spdlog::warn("boothd: camera unplugged");
      }
      queue_.post(Event{
          EventKind::kCameraChanged, {}, 0.0, ui::ErrorCode::kNone, p.description, p.present});
    });
  }
  if (!camera_script.empty()) {
    camera_script_thread_ = std::thread(
        [this, events = std::move(camera_script)]() mutable { camera_script_loop(events); });
  }
}

void Daemon::camera_script_loop(std::vector<device::CameraScriptEvent> events) {
  for (const device::CameraScriptEvent& e : events) {
    while (!stopping_ && Clock::now() - started_ < e.at)
      std::this_thread::sleep_for(milliseconds(10));
    if (stopping_) return;
    device::sim_set_present(*camera_watch_, e.present);
  }
}

Daemon::~Daemon() {
  stopping_ = true;
  cancel_ = true;
  if (worker_.joinable()) worker_.join();
  if (gpio_thread_.joinable()) gpio_thread_.join();
  if (camera_script_thread_.joinable()) camera_script_thread_.join();
}

void Daemon::run_worker(std::function<void()> task) {
  if (worker_.joinable()) worker_.join();  // the last task has posted its result already
  cancel_ = false;
  busy_ = true;
  worker_ = std::thread([this, task = std::move(task)] {
    struct Done {
      std::atomic<bool>& busy;
      ~Done() { busy = false; }
    } done{busy_};
    try {
      task();
    } catch (const Cancelled&) {
      queue_.post(Event{EventKind::kCancelled});
    } catch (const PipelineError& e) {
      queue_.post(Event{EventKind::kFailed, current_job_, 0.0, e.code(), e.what()});
    } catch (const storage::FileError& e) {
      // The stick's writes are PipelineErrors (export_set): a file error here is the spool's.
      queue_.post(
          Event{EventKind::kFailed, current_job_, 0.0, spool_failure(e.error_number()), e.what()});
    } catch (const std::exception& e) {
      queue_.post(Event{EventKind::kFailed, current_job_, 0.0, ui::ErrorCode::kInternal, e.what()});
    }
  });
}

State Daemon::error(ui::ErrorCode code, const std::string& reason) {
  indicator_.error = code;
  error_reason_ = reason;
  spdlog::error("boothd: {}: {}", ui::error_name(code), reason);
  return State::kError;
}

State Daemon::resume(const Event&) {
  std::vector<QuarantinedJob> quarantined;
  const std::vector<JobState> jobs = store_.load_all(quarantined);
  for (const auto& q : quarantined) spdlog::error("boothd: job {} quarantined: {}", q.id, q.reason);
  for (JobState j : jobs) {
    if (j.done == Step::kExported) {
      spdlog::info("boothd: job {} was exported to {}; removing its spool copy", j.id,
                   j.exported_to);
      store_.remove(j.id);
    } else if (j.failed) {
      spdlog::warn("boothd: job {} kept in the spool, given up: {}", j.id, j.error);
    } else if (j.done == Step::kNone) {
      j.failed = true;
      j.error = "the capture was interrupted (boothd stopped mid-capture); frames kept";
      store_.save(j);
      spdlog::warn("boothd: job {}: {}", j.id, j.error);
    } else if (j.done == Step::kBuilt) {
      spdlog::info("boothd: job {} resumes: export", j.id);
      to_export_.push_back(j.id);
    } else {
      spdlog::info("boothd: job {} resumes after step \"{}\"", j.id, step_name(j.done));
      to_process_.push_back(j.id);
    }
  }
  return no_camera_or(next_work(State::kIdle));
}

// Idle without a camera shows "no camera" (busy states go on: they do not need it).
State Daemon::no_camera_or(State otherwise) {
  if (otherwise != State::kIdle || camera_present_) return otherwise;
  return error(ui::ErrorCode::kNoCamera, "no depth camera is plugged in");
}

State Daemon::camera_changed(const Event& e) {
  if (state_ == State::kError) {
    if (!e.present || indicator_.error != ui::ErrorCode::kNoCamera) return State::kError;
    indicator_.error = ui::ErrorCode::kNone;
    return no_camera_or(next_work(State::kIdle));  // recovered
  }
  return no_camera_or(State::kIdle);
}

State Daemon::next_work(State otherwise) {
  if (!to_process_.empty()) {
    const std::string job = to_process_.front();
    to_process_.pop_front();
    return start_processing(job);
  }
  if (!to_export_.empty()) {
    if (!stick_present_) {
      spdlog::info("boothd: {} set{} waiting for a stick", to_export_.size(),
                   to_export_.size() == 1 ? "" : "s");
      return otherwise;
    }
    const std::string job = to_export_.front();
    return start_export(job);
  }
  return otherwise;
}

State Daemon::start_capture(const Event&) {
  if (!camera_present_) return error(ui::ErrorCode::kNoCamera, "no depth camera is plugged in");
  const std::size_t budget = static_cast<std::size_t>(cfg_.memory.budget_mb) << 20;
  if (need_known_ && need_.peak() > budget) {
    auto mib = [](std::size_t b) { return (b + (std::size_t{1} << 20) - 1) >> 20; };
    return error(ui::ErrorCode::kOverBudget,
                 fmt::format("memory.budget_mb = {}: a scan needs {} MiB: the reconstruction {} "
                             "MiB ({}x{} frames, {}^3 voxels of {} mm), the LOD set's simplifier "
                             "{} MiB ({} faces); raise the budget or lower camera.width, "
                             "recon.voxel_mm or pipeline.head_faces",
                             cfg_.memory.budget_mb, mib(need_.peak()), mib(need_.recon_bytes),
                             need_.width, need_.height, need_.volume_resolution,
                             cfg_.recon.voxel_mm, mib(need_.lod_bytes), need_.avatar_faces));
  }
  const std::uint64_t need = static_cast<std::uint64_t>(cfg_.storage.min_spool_free_mb) << 20;
  if (store_.free_bytes() < need) {
    return error(ui::ErrorCode::kSpoolFull,
                 fmt::format("{}: {} MiB free, a scan needs {} MiB; export or remove jobs first",
                             store_.spool().string(), store_.free_bytes() >> 20,
                             cfg_.storage.min_spool_free_mb));
  }
  const std::string source = options_.replay.empty() ? cfg_.camera.backend + ":" + cfg_.camera.uri
                                                     : options_.replay.string();
  JobState job = store_.create(unix_now(), source);
  job.body = body_choice_.take_for_scan();  // the next visitor starts from the default again
  if (!job.body.empty()) store_.save(job);
  current_job_ = job.id;
  spdlog::info("boothd: job {}: capturing from {}{}", job.id, source,
               job.body.empty() ? std::string() : ", body " + job.body);
  run_worker([this, job] {
    const std::filesystem::path dir = store_.job_dir(job.id);
    CaptureCamera camera;
    if (camera_watch_) {
      camera.present = &camera_present_;
      camera.reset = [this] { return camera_watch_->reset(); };
    }
    if (display_) {
      // The live depth preview: the subject's crop depths white to grey, the room black; about
      // 10 pictures a second (the display keeps only the latest anyway).
      const int near_mm = static_cast<int>(std::lround(cfg_.recon.crop_near_m * 1000.0));
      const int far_mm = static_cast<int>(std::lround(cfg_.recon.crop_far_m * 1000.0));
      camera.preview = [this, near_mm, far_mm](const device::DepthFrame& f) {
        if (f.index % 3 != 0 || f.width <= 0 || f.height <= 0) return;
        display_->show(ui::depth_preview(f.depth_mm, f.width, f.height, near_mm, far_mm));
      };
    }
    std::unique_ptr<LiveReconstruction> live;
    try {
      live = start_live_reconstruction(cfg_);
    } catch (const std::exception& e) {
      spdlog::warn("boothd: job {}: no reconstruction during the capture: {}", job.id, e.what());
    }
    const CaptureResult r = capture(
        cfg_, options_.replay, dir / "capture.oni", cancel_, [](std::string_view, double) {},
        camera, live.get());
    {
      const std::lock_guard<std::mutex> lock(live_m_);
      live_job_ = job.id;
      live_ = std::move(live);
    }
    JobState s = job;
    s.done = Step::kCaptured;
    s.source = r.source;
    s.up = r.up;
    store_.save(s);
    spdlog::info("boothd: job {}: captured {} frames{}", job.id, r.frames,
                 r.up ? fmt::format("; up from the accelerometer ({:.3f}, {:.3f}, {:.3f})",
                                    (*r.up)[0], (*r.up)[1], (*r.up)[2])
                      : std::string());
    queue_.post(Event{EventKind::kCaptured, job.id});
  });
  return State::kCapturing;
}

State Daemon::captured(const Event& e) {
  timings_[e.job].captured = Clock::now();
  timings_[e.job].captured_cpu_s = process_cpu_seconds();
  return start_processing(e.job);
}

State Daemon::start_processing(const std::string& id) {
  current_job_ = id;
  indicator_.progress = 0.0;
  run_worker([this, id] {
    const std::filesystem::path dir = store_.job_dir(id);
    JobState s = store_.load(id);
    s.attempts += 1;
    store_.save(s);
    if (s.attempts > kMaxStepStarts) {
      throw PipelineError(ui::ErrorCode::kInternal,
                          fmt::format("job {}: the step after \"{}\" was started {} times without "
                                      "finishing; kept in the spool, not retried",
                                      id, step_name(s.done), kMaxStepStarts));
    }
    auto report = [this](std::string_view stage, double p) {
      queue_.post(Event{EventKind::kProgress, {}, p, ui::ErrorCode::kNone, std::string(stage)});
    };
    std::unique_ptr<LiveReconstruction> live;
    {
      const std::lock_guard<std::mutex> lock(live_m_);
      if (live_job_ == id) live = std::move(live_);
      live_.reset();  // another job's (its processing never came): its memory goes now
      live_job_.clear();
    }
    while (s.done < Step::kBuilt) {
      if (cancel_) throw Cancelled();
      s.done = run_next_step(s, dir, cfg_, cancel_, report, renderer_.get(),
                             s.done == Step::kCaptured ? live.get() : nullptr);
      live.reset();  // the reconstruction's volume is not needed after its step
      s.error.clear();
      s.attempts = 1;  // the next step's first start (a finished step is progress)
      store_.save(s);
      spdlog::info("boothd: job {}: step \"{}\" done", id, step_name(s.done));
    }
    queue_.post(Event{EventKind::kProcessed, id});
  });
  return State::kProcessing;
}

State Daemon::progress(const Event& e) {
  indicator_.progress = e.progress;
  const std::string status =
      fmt::format("Processing {}: {} ({:.0f}%)", current_job_, e.text, 100.0 * e.progress);
  notifier_.status(status);
  spdlog::info("boothd: {}", status);
  return State::kProcessing;
}

State Daemon::processed(const Event& e) {
  timings_[e.job].processed = Clock::now();
  to_export_.push_back(e.job);
  if (!to_process_.empty()) return next_work(State::kProcessing);
  if (!stick_present_) {
    return error(ui::ErrorCode::kStickMissing,
                 "job " + e.job + " is ready; plug in a USB stick to take it home");
  }
  return start_export(e.job);
}

State Daemon::start_export(const std::string& id) {
  current_job_ = id;
  indicator_.progress = 0.0;
  run_worker([this, id] {
    const std::filesystem::path dir = store_.job_dir(id);
    const ExportResult r = export_set(dir / "set", stick_options_, cfg_.storage.library);
    JobState s = store_.load(id);
    s.done = Step::kExported;
    s.exported_to = r.set.string();
    store_.save(s);  // exported exactly once: the state is on disk before the copy goes
    store_.remove(id);
    spdlog::info("boothd: job {}: exported to {} ({} bytes), verified", id, r.set.string(),
                 r.bytes);
    queue_.post(Event{EventKind::kExported, id, 0.0, ui::ErrorCode::kNone, r.set.string()});
  });
  return State::kExporting;
}

State Daemon::exported(const Event& e) {
  timings_[e.job].exported = Clock::now();
  timings_[e.job].exported_cpu_s = process_cpu_seconds();
  timings_[e.job].set = e.text;
  last_set_ = e.text;
  if (options_.summary) {
    exported_jobs_.push_back(e.job);
  } else {
    timings_.erase(e.job);  // only the summary reads them: a day of scans keeps none
  }
  to_export_.erase(std::remove(to_export_.begin(), to_export_.end(), e.job), to_export_.end());
  stick_refusal_.clear();
  give_back_free_memory();
  const State next = next_work(State::kDone);
  return next;
}

State Daemon::failed(const Event& e) {
  ++jobs_failed_;
  if (state_ == State::kExporting) stick_refusal_ = e.text;
  if (!options_.summary) timings_.erase(e.job);
  if (!e.job.empty()) {
    try {
      if (std::filesystem::exists(store_.job_dir(e.job) / "state.json")) {
        JobState s = store_.load(e.job);
        s.error = e.text;
        // A full spool is not the scan's fault: this start does not count towards giving it up,
        // and the job waits in the spool for room (it resumes at the next start).
        if (e.code == ui::ErrorCode::kSpoolFull && s.attempts > 0) s.attempts -= 1;
        // A failed export is the stick's fault, never the scan's: the job stays to be exported
        // to the next stick however often that fails (s.attempts counts processing runs).
        if (state_ == State::kCapturing ||
            (state_ != State::kExporting && s.attempts >= kMaxStepFailures)) {
          s.failed = true;
        }
        store_.save(s);
      }
    } catch (const std::exception& x) {
      spdlog::error("boothd: job {}: cannot record the failure: {}", e.job, x.what());
    }
  }
  give_back_free_memory();
  return error(e.code, e.text);
}

State Daemon::cancel(const Event&) {
  spdlog::info("boothd: cancel requested in {}", state_name(state_));
  cancel_ = true;
  return state_;
}

State Daemon::cancelled(const Event&) {
  if (!current_job_.empty()) {
    try {
      JobState s = store_.load(current_job_);
      s.failed = true;
      s.error = "cancelled by the button";
      store_.save(s);
      spdlog::info("boothd: job {} cancelled; kept in the spool, not processed", current_job_);
    } catch (const std::exception& x) {
      spdlog::error("boothd: job {}: {}", current_job_, x.what());
    }
  }
  give_back_free_memory();
  return no_camera_or(next_work(State::kIdle));
}

State Daemon::stick_changed(const Event& e) {
  if (!e.present) return state_ == State::kError ? State::kError : State::kIdle;
  if (state_ == State::kError || state_ == State::kIdle || state_ == State::kDone) {
    if (!to_export_.empty()) return start_export(to_export_.front());
  }
  return state_ == State::kError ? State::kError : State::kIdle;
}

State Daemon::acknowledge(const Event&) {
  indicator_.error = ui::ErrorCode::kNone;
  return no_camera_or(next_work(State::kIdle));
}

State Daemon::eject(const Event&) {
  try {
    const std::optional<device::StickInfo> stick = device::find_stick(stick_options_);
    if (!stick) {
      spdlog::info("boothd: eject: no stick");
    } else {
      spdlog::info("boothd: eject: {}", device::eject_stick(*stick));
    }
  } catch (const std::exception& e) {
    spdlog::error("boothd: eject: {}", e.what());
  }
  return State::kIdle;
}

void Daemon::open_display() {
  const std::string& enabled = cfg_.display.enabled;
  if (enabled == "off") {
    spdlog::info("boothd: display.enabled = \"off\": no attached display");
    return;
  }
  const std::vector<ui::CardInfo> cards = ui::probe_cards();
  const std::optional<std::size_t> card = ui::choose_card(cards, cfg_.display.device);
  if (!card) {
    const std::string why =
        (cfg_.display.device.empty() ? "" : "display.device = " + cfg_.display.device + ": ") +
        ui::describe_cards(cards);
    // Said once, here: absent a display the booth shows nothing and says nothing more of it.
    if (enabled == "on") {
      spdlog::error("boothd: display.enabled = \"on\", but {}: no preview", why);
    } else {
      spdlog::info("boothd: no display ({}): no preview", why);
    }
    return;
  }
  try {
    display_ = std::make_unique<ui::Display>(cards[*card]);
    spdlog::info("boothd: display {}: the depth preview while capturing, the result when done",
                 display_->description());
  } catch (const ui::DisplayError& e) {
    spdlog::log(enabled == "on" ? spdlog::level::err : spdlog::level::warn,
                "boothd: no display: {}", e.what());
  }
}

// What the screen shows in each state: the preview frames while capturing (posted by the
// capture), the contact sheet of the set just exported when done, black otherwise.
void Daemon::show_on_display(State s) {
  if (!display_ || s == State::kCapturing) return;
  ui::Image picture;
  if (s == State::kDone && !last_set_.empty()) {
    try {
      picture = ui::read_png(last_set_ / "sheet.png");
    } catch (const std::exception& e) {
      spdlog::warn("boothd: display: no contact sheet to show: {}", e.what());
    }
  }
  display_->show(std::move(picture));
}

void Daemon::enter(State s) {
  show_on_display(s);
  indicator_.choice_blinks = 0;  // a new state's pattern; the choice itself stays
  if (s != State::kError) indicator_.error = ui::ErrorCode::kNone;
  if (s != State::kProcessing && s != State::kExporting) indicator_.progress = 0.0;
  state_ = s;
  entered_ = Clock::now();
  indicator_.indication = indication(s);
  std::string status = std::string(state_name(s));
  if (s == State::kError) status += ": " + std::string(ui::error_name(indicator_.error));
  notifier_.status(status);
}

void Daemon::dispatch(const Event& e) {
  for (const Row& row : table()) {
    if (row.from != state_ || row.event != e.kind) continue;
    const State from = state_;
    const State to = (this->*row.action)(e);
    if (e.kind != EventKind::kProgress || to != from) {
      spdlog::info("boothd: {} --{}--> {}", state_name(from), event_name(e.kind), state_name(to));
    }
    if (to != from || e.kind == EventKind::kFailed) enter(to);
    return;
  }
  if (e.kind == EventKind::kFailed) {  // a late failure (the state moved on): still logged
    spdlog::error("boothd: {} (in {}): {}", ui::error_name(e.code), state_name(state_), e.text);
  } else if (e.kind != EventKind::kProgress && e.kind != EventKind::kStickChanged &&
             e.kind != EventKind::kCameraChanged) {
    spdlog::debug("boothd: {} ignored in {}", event_name(e.kind), state_name(state_));
  }
}

void Daemon::gpio_loop() {
  ui::GestureOptions go;
  go.long_press = milliseconds(cfg_.gpio.long_press_ms);
  ui::GestureRecognizer start(go);  // button 0: start, cancel, long press = eject
  ui::GestureRecognizer body(go);   // button 1 (gpio.body_button): a press picks the next body
  while (!stopping_) {
    if (const auto edge = buttons_->wait_edge(milliseconds(20))) {
      if (edge->button == 1) {
        if (body.on_edge(edge->pressed, edge->time) == ui::Gesture::kPress) {
          queue_.post(Event{EventKind::kBody});
        }
        continue;
      }
      if (const auto g = start.on_edge(edge->pressed, edge->time)) {
        queue_.post(Event{*g == ui::Gesture::kPress ? EventKind::kPress : EventKind::kLongPress});
      }
    } else {
      if (start.on_tick(buttons_->now()) == ui::Gesture::kLongPress) {
        queue_.post(Event{EventKind::kLongPress});
      }
      static_cast<void>(body.on_tick(buttons_->now()));  // a long hold of it means nothing
    }
  }
}

// A choice nobody started a scan with (the visitor walked away) goes back to the default after
// pipeline.done_timeout_s, so that the next visitor does not inherit it.
void Daemon::forget_stale_body_choice(Clock::time_point now) {
  if (state_ != State::kIdle && state_ != State::kDone) return;
  if (body_choice_.forget_if_stale(now, std::chrono::seconds(cfg_.pipeline.done_timeout_s))) {
    spdlog::info("boothd: body: back to {} (no scan started within {} s)", body_choice_.current(),
                 cfg_.pipeline.done_timeout_s);
  }
}

// The visitor steps to the next body; the ready LED blinks its place in the list.
State Daemon::choose_body(const Event&) {
  const Clock::time_point now = Clock::now();
  const std::optional<std::size_t> place = body_choice_.next(now);
  if (!place) return state_;
  indicator_.choice_blinks = static_cast<int>(*place);
  indicator_.choice_at = now - entered_;
  spdlog::info("boothd: body: {} ({} of {}), for the next scan", body_choice_.current(), *place,
               body_choice_.count());
  return state_;
}

void Daemon::poll_stick() {
  bool present = false;
  try {
    const std::optional<device::StickInfo> stick = device::find_stick(stick_options_);
    // A read-only stick is present: the export tries it and shows why it cannot ("stick
    // unusable"), rather than the booth asking for a stick that is plugged in.
    present = stick.has_value();
  } catch (const std::exception& e) {
    spdlog::warn("boothd: {}", e.what());
  }
  if (present != stick_present_) {
    stick_present_ = present;
    stick_refusal_.clear();
    spdlog::info("boothd: stick {}", present ? "present" : "absent");
    dispatch(Event{EventKind::kStickChanged, {}, 0.0, ui::ErrorCode::kNone, {}, present});
  }
}

void Daemon::update_leds() {
  const ui::LedLevels levels = ui::led_levels(indicator_, Clock::now() - entered_);
  for (std::size_t i = 0; i < levels.size() && i < leds_->count(); ++i) leds_->set(i, levels[i]);
}

bool Daemon::idle_and_finished() const {
  const double since_start = std::chrono::duration<double>(Clock::now() - started_).count();
  if (since_start < script_end_s_ + 3.0) return false;  // a long press lasts a while
  if (state_ == State::kError) return true;
  // Jobs waiting for a stick are finished with too when none is in or the one in refused them.
  return (state_ == State::kIdle || state_ == State::kDone) && !busy_ && to_process_.empty() &&
         (to_export_.empty() || !stick_present_ || !stick_refusal_.empty());
}

int Daemon::run() {
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  std::signal(SIGUSR1, on_press_signal);
  stick_present_ = false;
  enter(State::kIdle);
  update_leds();
  gpio_thread_ = std::thread([this] { gpio_loop(); });
  notifier_.ready();
  spdlog::info("boothd: ready; spool {}, stick under {}{}", cfg_.storage.spool.string(),
               stick_options_.media_root.string(), stick_options_.folder ? " (a folder)" : "");
  poll_stick();
  dispatch(Event{EventKind::kStart});

  Clock::time_point last_watchdog = Clock::now();
  Clock::time_point last_stick_poll = Clock::now();
  const auto watchdog_every = notifier_.watchdog_interval();
  while (g_signal.load() == 0) {
    if (auto e = queue_.wait_for(milliseconds(20))) dispatch(*e);
    for (int n = g_presses.exchange(0); n > 0; --n) {
      spdlog::info("boothd: SIGUSR1: a press of the button");
      dispatch(Event{EventKind::kPress});
    }
    const Clock::time_point now = Clock::now();
    if (now - last_stick_poll >= milliseconds(500)) {
      last_stick_poll = now;
      poll_stick();
    }
    if (state_ == State::kDone &&
        now - entered_ >= std::chrono::seconds(cfg_.pipeline.done_timeout_s)) {
      dispatch(Event{EventKind::kTimeout});
    }
    forget_stale_body_choice(now);
    update_leds();
    if (watchdog_every && now - last_watchdog >= *watchdog_every) {
      notifier_.watchdog();
      last_watchdog = now;
    }
    if (options_.exit_when_idle && idle_and_finished()) break;
  }
  notifier_.stopping();
  stopping_ = true;
  if (g_signal.load() != 0) {
    spdlog::info("boothd: signal {}: stopping; unfinished jobs resume at the next start",
                 g_signal.load());
    cancel_ = true;
  }
  if (worker_.joinable()) worker_.join();
  if (gpio_thread_.joinable()) gpio_thread_.join();
  if (camera_script_thread_.joinable()) camera_script_thread_.join();
  if (options_.summary) print_summary();
  if (state_ != State::kError && !to_export_.empty() && !stick_refusal_.empty()) {
    spdlog::error("boothd: stopped with {} job(s) not exported: the stick refused them: {}",
                  to_export_.size(), stick_refusal_);
    return kExitFailed;
  }
  return state_ == State::kError ? kExitFailed : kExitOk;
}

core::LodManifest Daemon::exported_manifest(const std::filesystem::path& set) const {
  // <stick root>/<storage.library>/<set id>: read back as the export wrote it, beneath the
  // stick's root by descriptor, never by the path a link on the stick could redirect.
  std::filesystem::path root = set.parent_path();
  for (const auto& part : std::filesystem::path(cfg_.storage.library)) {
    if (!part.empty()) root = root.parent_path();
  }
  return core::read_manifest_beneath(root, cfg_.storage.library, set.filename().string());
}

void Daemon::print_summary() const {
  if (state_ == State::kError) {
    fmt::print("booth: ended in Error: {}: {}\n", ui::error_name(indicator_.error), error_reason_);
  } else if (!to_export_.empty() && !stick_refusal_.empty()) {
    fmt::print("booth: ended in {} with {} job(s) waiting for another stick: {}\n",
               state_name(state_), to_export_.size(), stick_refusal_);
  }
  for (const std::string& id : exported_jobs_) {
    const Timing& t = timings_.at(id);
    fmt::print("job {} -> {}\n", id, t.set);
    try {
      const core::LodManifest m = exported_manifest(t.set);
      fmt::print("  {:<8} {:>8}\n", "level", "faces");
      for (std::size_t i = 0; i < m.faces.size(); ++i) {
        fmt::print("  lod{:<5} {:>8}\n", i, m.faces[i]);
      }
      fmt::print("  {} files, manifest SHA-256 {}\n", m.files.size() + 1, m.manifest_sha256);
    } catch (const std::exception& e) {
      fmt::print("  (cannot read its manifest: {})\n", e.what());
    }
    auto secs = [](Clock::time_point a, Clock::time_point b) {
      return std::chrono::duration<double>(b - a).count();
    };
    if (t.captured.time_since_epoch().count() != 0) {
      fmt::print("  capture end -> set built {:.1f} s, -> verified on the stick {:.1f} s\n",
                 secs(t.captured, t.processed), secs(t.captured, t.exported));
      // CPU time does not depend on what else the machine runs: with nothing else on it, the wall
      // time above is about this divided by the cores the reconstruction keeps busy.
      fmt::print("  capture end -> verified: {:.1f} s of CPU (all of boothd's threads)\n",
                 t.exported_cpu_s - t.captured_cpu_s);
    }
  }
}

}  // namespace

double script_end_seconds(const std::string& script) {
  static const std::regex at(R"(@([0-9]+(?:\.[0-9]*)?)(ms|s))");
  double end = 0.0;
  for (auto it = std::sregex_iterator(script.begin(), script.end(), at);
       it != std::sregex_iterator(); ++it) {
    const double v = std::stod((*it)[1].str()) * ((*it)[2].str() == "ms" ? 0.001 : 1.0);
    end = std::max(end, v);
  }
  return end;
}

int run_daemon(const DaemonOptions& options) {
  Daemon daemon(options);
  return daemon.run();
}

}  // namespace booth::firmware
