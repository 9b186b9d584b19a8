// SPDX-License-Identifier: Apache-2.0
#pragma once
// Long-lived worker threads for the reconstruction's parallel loops (core::ReconSettings::
// run_parallel). core keeps no threads of its own; boothd owns these for the process's life,
// idle on a condition variable between loops. One loop runs at a time: a second caller waits.

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace booth::firmware {

class Workers {
 public:
  Workers() = default;
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;

  ~Workers() {
    {
      const std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
  }

  // job(t) for t in [0, n): t = 0 on the caller, the others on workers (started the first time
  // they are needed); returns when all have finished. n >= 1.
  void run(int n, const std::function<void(int)>& job) {
    const std::lock_guard<std::mutex> one_at_a_time(serial_);
    while (static_cast<int>(threads_.size()) < n - 1) {
      const int id = static_cast<int>(threads_.size()) + 1;
      threads_.emplace_back([this, id] { work(id); });
    }
    {
      const std::lock_guard<std::mutex> lock(m_);
      job_ = &job;
      wanted_ = n - 1;
      busy_ = n - 1;
      ++generation_;
    }
    wake_.notify_all();
    job(0);
    std::unique_lock<std::mutex> lock(m_);
    done_.wait(lock, [&] { return busy_ == 0; });
    job_ = nullptr;
  }

 private:
  void work(int id) {
    std::uint64_t seen = 0;
    for (;;) {
      const std::function<void(int)>* job = nullptr;
      {
        std::unique_lock<std::mutex> lock(m_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        if (id > wanted_) continue;  // this loop needs fewer threads
        job = job_;
      }
      (*job)(id);
      const std::lock_guard<std::mutex> lock(m_);
      if (--busy_ == 0) done_.notify_one();
    }
  }

  std::mutex serial_;
  std::mutex m_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> threads_;
  const std::function<void(int)>* job_ = nullptr;
  int wanted_ = 0, busy_ = 0;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
};

}  // namespace booth::firmware
