// SPDX-License-Identifier: Apache-2.0
// The error taxonomy (booth/config/errors.hpp) and the one guard that maps it to exit codes
// (firmware/src/guard.hpp): each module's error is of the kind its callers expect, and each kind
// gets its documented code and one log line that names the input where the error cannot.

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <new>
#include <sstream>
#include <string>
#include <type_traits>

#include "booth/config/config_error.hpp"
#include "booth/config/errors.hpp"
#include "booth/core/cut.hpp"
#include "booth/core/fusion.hpp"
#include "booth/core/head.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/lod_library.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/simplify.hpp"
#include "booth/device/camera_watch.hpp"
#include "booth/device/depth_source.hpp"
#include "booth/device/gpio.hpp"
#include "booth/device/storage.hpp"
#include "booth/device/virtual_kinect.hpp"
#include "booth/storage/file_io.hpp"
#include "booth/ui/display.hpp"
#include "booth/ui/image.hpp"
#include "booth/ui/renderer.hpp"
#include "daemon/job_store.hpp"
#include "guard.hpp"
#include "outputs.hpp"

namespace {

using booth::BudgetError;
using booth::DataError;
using booth::DeviceError;
using booth::InputError;

// Every module error, by the kind its callers catch it as.
static_assert(std::is_base_of_v<InputError, booth::config::ConfigError>);
static_assert(std::is_base_of_v<InputError, booth::core::MeshIoError>);
static_assert(std::is_base_of_v<InputError, booth::storage::FileError>);
static_assert(std::is_base_of_v<InputError, booth::core::LodLibraryError>);
static_assert(std::is_base_of_v<InputError, booth::core::FusionError>);
static_assert(std::is_base_of_v<InputError, booth::core::TemplateError>);
static_assert(std::is_base_of_v<DataError, booth::core::CutError>);
static_assert(std::is_base_of_v<DataError, booth::core::HeadFrameError>);
static_assert(std::is_base_of_v<DataError, booth::core::HoleError>);
static_assert(std::is_base_of_v<BudgetError, booth::core::MemoryBudgetError>);
static_assert(std::is_base_of_v<DeviceError, booth::device::DepthSourceError>);
static_assert(std::is_base_of_v<DeviceError, booth::device::StorageError>);
static_assert(std::is_base_of_v<DeviceError, booth::device::CameraWatchError>);
static_assert(std::is_base_of_v<DeviceError, booth::device::GpioError>);
static_assert(std::is_base_of_v<InputError, booth::device::VirtualKinectConfigError>);
static_assert(std::is_base_of_v<DeviceError, booth::ui::RenderError>);
static_assert(std::is_base_of_v<DeviceError, booth::ui::DisplayError>);
static_assert(std::is_base_of_v<InputError, booth::ui::PngError>);
static_assert(std::is_base_of_v<InputError, booth::firmware::JobError>);
static_assert(std::is_base_of_v<InputError, booth::firmware::OutputError>);
// InputError stays a std::invalid_argument: code that caught that before still catches it.
static_assert(std::is_base_of_v<std::invalid_argument, InputError>);

// The guard's exit code and log line for `thrown`, as `booth simplify in.ply ...` would give them.
template <class E>
std::pair<int, std::string> guarded(const E& thrown, const std::string& input = "in.ply") {
  std::ostringstream log;
  auto logger = std::make_shared<spdlog::logger>(
      "test", std::make_shared<spdlog::sinks::ostream_sink_st>(log));
  logger->set_pattern("%v");
  const auto previous = spdlog::default_logger();
  spdlog::set_default_logger(logger);
  int code = -1;
  try {
    throw thrown;
  } catch (...) {
    code = booth::firmware::exit_code_for_current_exception("simplify", input);
  }
  spdlog::set_default_logger(previous);
  return {code, log.str()};
}

TEST(ErrorGuard, AnInputErrorNamesItselfAndExits3) {
  const auto [code, log] = guarded(booth::core::MeshIoError("head.ply: read: truncated"));
  EXPECT_EQ(code, booth::firmware::kExitInput);
  EXPECT_EQ(log, "simplify: head.ply: read: truncated\n");
}

TEST(ErrorGuard, ADataErrorIsNamedAfterTheCommandsInput) {
  const auto [code, log] = guarded(booth::core::CutError("cut: the plane misses the mesh"));
  EXPECT_EQ(code, booth::firmware::kExitInput);
  EXPECT_EQ(log, "simplify: in.ply: cut: the plane misses the mesh\n");
}

TEST(ErrorGuard, APlainPreconditionCountsAsADataError) {
  const auto [code, log] = guarded(std::invalid_argument("the mesh is not manifold"));
  EXPECT_EQ(code, booth::firmware::kExitInput);
  EXPECT_EQ(log, "simplify: in.ply: the mesh is not manifold\n");
}

TEST(ErrorGuard, WithoutAnInputTheReasonStandsAlone) {
  const auto [code, log] = guarded(std::invalid_argument("no mesh"), "");
  EXPECT_EQ(code, booth::firmware::kExitInput);
  EXPECT_EQ(log, "simplify: no mesh\n");
}

TEST(ErrorGuard, OverTheBudgetExits4) {
  EXPECT_EQ(guarded(booth::core::MemoryBudgetError("needs 900 MiB, budget 256")).first,
            booth::firmware::kExitBudget);
  const auto [code, log] = guarded(std::bad_alloc());
  EXPECT_EQ(code, booth::firmware::kExitBudget);
  EXPECT_NE(log.find("in.ply: out of memory"), std::string::npos) << log;
}

TEST(ErrorGuard, ADeviceExits6AndNoDisplay7) {
  EXPECT_EQ(guarded(booth::ui::RenderError("glLinkProgram failed")).first,
            booth::firmware::kExitDevice);
  EXPECT_EQ(guarded(booth::device::DepthSourceError("openni2: open: no device")).first,
            booth::firmware::kExitDevice);
  const auto [code, log] = guarded(booth::ui::NoDisplayError("eglInitialize failed"));
  EXPECT_EQ(code, booth::firmware::kExitNoDisplay);
  EXPECT_EQ(log, "simplify: no EGL display: eglInitialize failed\n");
}

TEST(ErrorGuard, AnythingElseIsABugExit70) {
  const auto [code, log] = guarded(booth::InternalError("sha256: digest final failed"));
  EXPECT_EQ(code, booth::firmware::kExitInternal);
  EXPECT_NE(log.find("internal error (please report it): sha256"), std::string::npos) << log;
  EXPECT_EQ(guarded(std::runtime_error("fork: EAGAIN")).first, booth::firmware::kExitInternal);
  EXPECT_EQ(guarded(42).first, booth::firmware::kExitInternal);
}

}  // namespace
