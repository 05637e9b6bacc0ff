// A progress line on stderr for runs longer than a second, only when stderr is a
// terminal: jobs done, rate and time left.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <thread>

namespace uampc::app {

class Progress {
 public:
  explicit Progress(bool enabled);
  ~Progress();
  void update(std::size_t done, std::size_t total);

 private:
  void loop();
  bool enabled_;
  std::atomic<std::size_t> done_{0}, total_{0};
  std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool finished_ = false;
  bool printed_ = false;
  std::thread thread_;
};

}  // namespace uampc::app
