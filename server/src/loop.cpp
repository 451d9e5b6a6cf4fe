#include "lfd/server/loop.hpp"

#include "lfd/realtime.hpp"

namespace lfd::server {

ControlLoop::ControlLoop(Options o, std::function<void()> tick, std::function<void(const std::string&)> failed,
                         std::function<double()> clock)
    : opt_(o), tick_(std::move(tick)), failed_(std::move(failed)), clock_(std::move(clock)) {}

void ControlLoop::start() {
  if (running_.exchange(true)) return;
  jobs_.open();
  thread_ = std::thread([this] {
    // A paced loop (real time, a real robot) must wake on time whatever else loads the cores: it runs
    // under SCHED_FIFO where that is permitted. Never as fast as possible (it would take a core whole).
    if (paced() && opt_.realtime_priority > 0) realtime_ = make_this_thread_realtime(opt_.realtime_priority);
    loop();
  });
}

void ControlLoop::stop() {
  if (!running_.exchange(false)) return;
  jobs_.wake();
  if (thread_.joinable()) thread_.join();
}

void ControlLoop::post(std::function<void()> f) {
  if (jobs_.post(f)) return;
  std::lock_guard<std::mutex> lock(inline_mu_);
  f();
}

void ControlLoop::loop() {
  using clock = std::chrono::steady_clock;
  auto ms = [](clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  const bool is_paced = paced();
  Pacer pacer(is_paced ? opt_.speed : 1.0);
  auto clock_now = [&] { return clock_ ? clock_() : 1e-3 * static_cast<double>(ticks_); };
  pacer.start(clock_now());
  auto due = clock::now();
  clock::duration in_jobs{};  // time spent on jobs since the last tick
  auto run_jobs = [&] {
    std::deque<JobQueue::Job> jobs = jobs_.take();
    if (jobs.empty()) return;
    const auto t = clock::now();
    for (auto& j : jobs) j();
    in_jobs += clock::now() - t;
  };
  while (running_) {
    run_jobs();
    // Wait for the next tick, but take jobs at once.
    if (is_paced && jobs_.wait_until(due)) continue;
    const auto started = clock::now();
    try {
      tick_();
    } catch (const std::exception& e) {
      failed_(e.what());
    }
    ++ticks_;
    {
      const auto ended = clock::now();
      std::lock_guard<std::mutex> lock(stats_mu_);
      if (is_paced) {
        late_.add(ms(ended - due));
        woke_.add(ms(started - due));
      }
      duration_.add(ms(ended - started));
      jobs_ms_.add(ms(in_jobs));
      in_jobs = {};
    }
    if (is_paced) due = pacer.due(clock_now());
  }
  // Jobs posted while stopping still run (their callers wait for them); later ones run inline.
  jobs_.close();
  run_jobs();
}

nlohmann::json ControlLoop::stats(bool reset) {
  std::lock_guard<std::mutex> lock(stats_mu_);
  nlohmann::json j = {{"late", late_.to_json()}, {"woke", woke_.to_json()}, {"jobs", jobs_ms_.to_json()}, {"duration", duration_.to_json()}};
  if (reset)
    for (Histogram* h : {&late_, &woke_, &jobs_ms_, &duration_}) h->reset();
  return j;
}

}  // namespace lfd::server
