#include "lfd/server/stream.hpp"

#include <algorithm>
#include <utility>

namespace lfd::server {

Message Subscription::pop(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mu_);
  if (!cv_.wait_for(lock, timeout, [&] { return closed_ || !q_.empty(); }) || closed_) return nullptr;
  Message m = std::move(q_.front().first);
  q_.pop_front();
  return m;
}

Message Subscription::try_pop() {
  std::lock_guard<std::mutex> lock(mu_);
  if (closed_ || q_.empty()) {
    armed_ = true;
    return nullptr;
  }
  Message m = std::move(q_.front().first);
  q_.pop_front();
  return m;
}

void Subscription::set_notify(std::function<void()> f) {
  std::lock_guard<std::mutex> lock(notify_mu_);
  notify_ = std::move(f);
}

void Subscription::wake(bool was_armed) {
  if (!was_armed) return;
  std::lock_guard<std::mutex> lock(notify_mu_);
  if (notify_) notify_();
}

void Subscription::push(Message m, bool replaceable) {
  bool was_armed = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closed_) return;
    was_armed = std::exchange(armed_, false);
    if (q_.size() >= capacity_) {
      const auto old = std::find_if(q_.begin(), q_.end(), [](const auto& e) { return e.second; });
      if (old != q_.end()) {
        q_.erase(old);
        ++dropped_;
      } else if (replaceable) {
        ++dropped_;
        m = nullptr;  // the queue is full of messages that must arrive: this frame goes
      } else {
        closed_ = true;  // too slow for messages that must arrive: the client reconnects
        q_.clear();
        cv_.notify_all();
        was_armed = true;  // the writer must see that it is closed
      }
    }
    if (!closed_ && m) q_.emplace_back(std::move(m), replaceable);
  }
  cv_.notify_one();
  wake(was_armed);
}

void Subscription::close() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closed_) return;
    closed_ = true;
    cv_.notify_all();
  }
  wake(true);
}

bool Subscription::closed() const {
  std::lock_guard<std::mutex> lock(mu_);
  return closed_;
}

uint64_t Subscription::dropped() const {
  std::lock_guard<std::mutex> lock(mu_);
  return dropped_;
}

size_t Subscription::queued() const {
  std::lock_guard<std::mutex> lock(mu_);
  return q_.size();
}

std::shared_ptr<Subscription> Hub::subscribe(const std::vector<Message>& initial, unsigned topics) {
  auto s = std::make_shared<Subscription>(capacity_, topics | kViews);
  for (const auto& m : initial)
    if (m) s->push(m, false);
  std::lock_guard<std::mutex> lock(mu_);
  subs_.push_back(s);
  return s;
}

void Hub::publish(const Message& m, bool replaceable, unsigned topic) {
  std::vector<std::shared_ptr<Subscription>> live;
  {
    std::lock_guard<std::mutex> lock(mu_);
    std::erase_if(subs_, [&](const std::weak_ptr<Subscription>& w) {
      auto s = w.lock();
      if (!s || s->closed()) return true;
      if (s->wants(topic)) live.push_back(std::move(s));
      return false;
    });
  }
  for (const auto& s : live) s->push(m, replaceable);
}

void Hub::close_all() {
  std::lock_guard<std::mutex> lock(mu_);
  for (auto& w : subs_)
    if (auto s = w.lock()) s->close();
  subs_.clear();
}

size_t Hub::clients(unsigned topic) {
  std::lock_guard<std::mutex> lock(mu_);
  std::erase_if(subs_, [](const std::weak_ptr<Subscription>& w) { return w.expired(); });
  return static_cast<size_t>(std::count_if(subs_.begin(), subs_.end(), [&](const std::weak_ptr<Subscription>& w) {
    const auto s = w.lock();
    return s && s->wants(topic);
  }));
}

}  // namespace lfd::server
