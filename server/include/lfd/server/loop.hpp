#pragma once
// The two halves of a paced control loop, shared by the operator server (App) and lfd-sim-ros:
//   JobQueue  work that any thread hands to the loop's thread, run there in order between ticks (so
//             requests and ticks never race); the loop waits for its next tick or the next job,
//             whichever comes first, so a request never waits for a tick.
//   Pacer     when a tick is due on the wall clock, for a clock that advances in simulated (or robot)
//             seconds at `speed` of them per wall second; after the loop fell behind by more than
//             `resync` (a stall: a long job, a debugger), it carries on from now instead of racing
//             through the missed ticks.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <utility>

namespace lfd::server {

class JobQueue {
 public:
  using Job = std::function<void()>;
  using clock = std::chrono::steady_clock;
  /// Queue a job for the loop; false (nothing queued) while the loop does not take jobs (before
  /// open(), after close()): then the caller runs it itself.
  bool post(Job job) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (!open_) return false;
      jobs_.push_back(std::move(job));
    }
    cv_.notify_one();
    return true;
  }
  /// The loop thread: every job queued so far, to run in order.
  std::deque<Job> take() {
    std::lock_guard<std::mutex> lock(mu_);
    return std::exchange(jobs_, {});
  }
  /// The loop thread: wait until `due`, a job or wake(); true when a job or wake() ended the wait.
  bool wait_until(clock::time_point due) {
    std::unique_lock<std::mutex> lock(mu_);
    const bool early = cv_.wait_until(lock, due, [&] { return !jobs_.empty() || woken_; });
    woken_ = false;
    return early;
  }
  /// End the loop's current (or next) wait: the loop should look at its stop flag.
  void wake() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      woken_ = true;
    }
    cv_.notify_all();
  }
  /// The loop starts taking jobs.
  void open() {
    std::lock_guard<std::mutex> lock(mu_);
    open_ = true;
  }
  /// The loop takes no more jobs: post() is false from here on (what was queued is still take()n).
  void close() {
    std::lock_guard<std::mutex> lock(mu_);
    open_ = false;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  bool open_ = false, woken_ = false;
};

class Pacer {
 public:
  using clock = std::chrono::steady_clock;
  explicit Pacer(double speed, std::chrono::milliseconds resync = std::chrono::milliseconds(100)) : speed_(speed), resync_(resync) {}
  /// Time t (s of the loop's clock) is now.
  void start(double t) {
    t0_ = t;
    wall0_ = clock::now();
  }
  /// When time t is due on the wall clock; if that is more than `resync` ago, t is now instead.
  clock::time_point due(double t) {
    const auto due = wall0_ + std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>((t - t0_) / speed_));
    const auto now = clock::now();
    if (now - due <= resync_) return due;
    t0_ = t;
    wall0_ = now;
    return now;
  }

 private:
  double speed_;
  std::chrono::milliseconds resync_;
  double t0_ = 0;
  clock::time_point wall0_ = clock::now();
};

}  // namespace lfd::server
