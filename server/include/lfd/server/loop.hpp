#pragma once
// A paced control loop and its two halves, shared by the operator server (App) and lfd-sim-ros:
//   ControlLoop  a thread that ticks at a pace (or as fast as possible) and runs the jobs other threads
//             hand it between ticks; its timing for /diagnostics. Built from the two below.
//   JobQueue  work that any thread hands to the loop's thread, run there in order between ticks (so
//             requests and ticks never race); the loop waits for its next tick or the next job,
//             whichever comes first, so a request never waits for a tick.
//   Pacer     when a tick is due on the wall clock, for a clock that advances in simulated (or robot)
//             seconds at `speed` of them per wall second; after the loop fell behind by more than
//             `resync` (a stall: a long job, a debugger), it carries on from now instead of racing
//             through the missed ticks.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "lfd/server/histogram.hpp"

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

/// A control loop in a thread of its own. Each period: the jobs queued so far (in order), then one
/// tick; while it waits for the next tick it takes jobs at once, so a request never waits a tick.
/// Paced (speed > 0): the loop's clock advances `speed` of its seconds per wall second (Pacer), and the
/// thread runs under SCHED_FIFO where permitted; unpaced (speed 0): ticks as fast as possible (tests).
/// A tick that throws is handed to `failed` and the loop goes on (its top-level guard).
class ControlLoop {
 public:
  struct Options {
    double speed = 1.0;  // loop seconds per wall second; 0: as fast as possible
    int realtime_priority = 40;  // SCHED_FIFO priority of a paced loop (0: none)
  };
  /// clock: the loop's seconds (a simulated world's time); null: the ticks counted, 1 ms each.
  ControlLoop(Options o, std::function<void()> tick, std::function<void(const std::string&)> failed,
              std::function<double()> clock = nullptr);
  ~ControlLoop() { stop(); }
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  void start();
  /// Idempotent; jobs queued before it still run, later ones run on the caller's thread.
  void stop();
  [[nodiscard]] bool running() const { return running_; }
  /// Whether the loop's thread runs under SCHED_FIFO.
  [[nodiscard]] bool realtime() const { return realtime_; }
  [[nodiscard]] bool paced() const { return opt_.speed > 0; }

  /// Run f on the loop's thread between ticks and wait for its result (its exception is rethrown
  /// here). Without a loop thread (not started, stopped) f runs here, one such caller at a time.
  /// Never call it from the loop's thread.
  template <class F>
  auto run(F f) -> decltype(f()) {
    using R = decltype(f());
    auto task = std::make_shared<std::packaged_task<R()>>(std::move(f));
    auto fut = task->get_future();
    if (!jobs_.post([task] { (*task)(); })) {
      std::lock_guard<std::mutex> lock(inline_mu_);
      (*task)();
    }
    return fut.get();
  }
  /// Queue f for the loop's thread without waiting (run here when there is no loop thread).
  void post(std::function<void()> f);

  /// Timing since start (or the last reset), ms: "late", how long after its due time on the wall clock
  /// each tick was done, and "woke", when it began (paced loops only); "jobs", the time the jobs took
  /// since the tick before; the tick's "duration".
  nlohmann::json stats(bool reset = false);

 private:
  void loop();
  Options opt_;
  std::function<void()> tick_;
  std::function<void(const std::string&)> failed_;
  std::function<double()> clock_;
  std::thread thread_;
  std::atomic<bool> running_{false}, realtime_{false};
  long ticks_ = 0;  // loop thread
  JobQueue jobs_;
  std::mutex inline_mu_;  // jobs run outside the loop thread run one at a time
  std::mutex stats_mu_;
  Histogram late_, woke_, jobs_ms_, duration_;
};

}  // namespace lfd::server
