#pragma once
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <string>
#include <thread>

namespace lfd::server {

/// Jobs on a thread of their own, done one at a time in the order they were queued, so that whoever
/// queues them (the control loop) never waits for them: the data directory's writes (a demonstration
/// with its fsyncs takes 5-50 ms on a laptop's disk, and seconds on a stalled network mount) and the
/// skill's learning (DTW of a few demonstrations: tens of ms). Thread-safe.
class SerialWorker {
 public:
  SerialWorker();
  ~SerialWorker();  // does every queued job, then ends
  SerialWorker(const SerialWorker&) = delete;
  SerialWorker& operator=(const SerialWorker&) = delete;

  /// Queue a job (a write). The future gives "" once it succeeded, or why it failed (the exception's text);
  /// on_failure(why) runs on the writer thread before the future is ready.
  std::shared_future<std::string> submit(std::function<void()> write, std::function<void(const std::string&)> on_failure = {});
  /// Do every queued job, then end the thread; later submits run on the caller's thread. Idempotent.
  void stop();
  /// Jobs queued and not finished.
  [[nodiscard]] size_t pending() const;

 private:
  struct Job {
    std::function<void()> write;
    std::function<void(const std::string&)> on_failure;
    std::promise<std::string> done;
  };
  static void run(Job& j);
  void loop();

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  size_t running_ = 0;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace lfd::server
