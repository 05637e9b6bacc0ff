#include "progress.hpp"

#include <cstdio>

#include <unistd.h>

namespace uampc::app {

Progress::Progress(bool enabled) : enabled_(enabled && ::isatty(STDERR_FILENO)) {
  start_ = std::chrono::steady_clock::now();
  if (enabled_) thread_ = std::thread([this] { loop(); });
}

Progress::~Progress() {
  if (!enabled_) return;
  {
    std::lock_guard lock(mutex_);
    finished_ = true;
  }
  cv_.notify_all();
  thread_.join();
  if (printed_) std::fputs("\r\033[K", stderr);
}

void Progress::update(std::size_t done, std::size_t total) {
  done_ = done;
  total_ = total;
}

void Progress::loop() {
  std::unique_lock lock(mutex_);
  // Quiet for the first second, then four updates a second.
  if (cv_.wait_for(lock, std::chrono::seconds(1), [this] { return finished_; })) return;
  do {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const std::size_t done = done_, total = total_;
    const double rate = done / elapsed;
    const double left = rate > 0 ? (static_cast<double>(total - done)) / rate : 0.0;
    constexpr int kWidth = 30;
    const int filled = total ? static_cast<int>(kWidth * done / total) : 0;
    char bar[kWidth + 1];
    for (int i = 0; i < kWidth; ++i) bar[i] = i < filled ? '#' : '.';
    bar[kWidth] = '\0';
    std::fprintf(stderr, "\r[%s] %zu/%zu jobs  %.1f jobs/s  %.0f s left\033[K", bar, done, total, rate, left);
    std::fflush(stderr);
    printed_ = true;
  } while (!cv_.wait_for(lock, std::chrono::milliseconds(250), [this] { return finished_; }));
}

}  // namespace uampc::app
