#include "lfd/server/worker.hpp"

#include <cstdio>
#include <exception>

namespace lfd::server {

SerialWorker::SerialWorker() : thread_([this] { loop(); }) {}

SerialWorker::~SerialWorker() { stop(); }

void SerialWorker::run(Job& j) {
  std::string why;
  try {
    j.write();
  } catch (const std::exception& e) {
    why = e.what();
    if (why.empty()) why = "unknown error";
  }
  if (!why.empty() && j.on_failure) {
    try {
      j.on_failure(why);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "lfd-server: undoing a failed write failed too: %s\n", e.what());
    }
  }
  j.done.set_value(why);
}

std::shared_future<std::string> SerialWorker::submit(std::function<void()> write, std::function<void(const std::string&)> on_failure) {
  Job j{std::move(write), std::move(on_failure), {}};
  std::shared_future<std::string> f = j.done.get_future().share();
  {
    std::unique_lock<std::mutex> lock(mu_);
    if (!stopping_) {
      jobs_.push_back(std::move(j));
      cv_.notify_one();
      return f;
    }
  }
  run(j);  // stopped: on the caller's thread
  return f;
}

void SerialWorker::loop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    cv_.wait(lock, [&] { return !jobs_.empty() || stopping_; });
    if (jobs_.empty()) return;  // stopping, and every queued write done
    Job j = std::move(jobs_.front());
    jobs_.pop_front();
    ++running_;
    lock.unlock();
    run(j);
    lock.lock();
    --running_;
  }
}

void SerialWorker::stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

size_t SerialWorker::pending() const {
  std::lock_guard<std::mutex> lock(mu_);
  return jobs_.size() + running_;
}

}  // namespace lfd::server
