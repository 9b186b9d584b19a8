// SPDX-License-Identifier: Apache-2.0
#pragma once
// A thread that runs jobs one at a time, in order: the one thread that owns the EGL context
// (STYLE.md 8: the context stays on its own thread). Private to ui.

#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <thread>
#include <type_traits>
#include <utility>

namespace booth::ui {

class RenderThread {
 public:
  RenderThread();
  // Runs the jobs already queued, then stops and joins.
  ~RenderThread();
  RenderThread(const RenderThread&) = delete;
  RenderThread& operator=(const RenderThread&) = delete;

  // Runs f() on the thread and waits for it: returns its result or rethrows its exception.
  // Must not be called from a job (it would wait for itself).
  template <class F>
  std::invoke_result_t<F&> run(F&& f) {
    using R = std::invoke_result_t<F&>;
    std::packaged_task<R()> task(std::forward<F>(f));
    std::future<R> result = task.get_future();
    post([&task] { task(); });
    return result.get();
  }

  [[nodiscard]] bool on_this_thread() const {
    return std::this_thread::get_id() == thread_.get_id();
  }

 private:
  void post(std::function<void()> job);
  void loop();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace booth::ui
