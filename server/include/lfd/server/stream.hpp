#pragma once
// The stream hub: one producer (the server's publisher thread) fans messages out to every WebSocket
// client through a bounded queue per client. Publishing never blocks on a client: when a client's queue
// is full, its oldest replaceable message (a state frame, superseded by the next one anyway) is dropped;
// a client so slow that its queue is full of messages that must not be dropped (events, precision,
// trajectories, drawing) is closed, and reconnects to a fresh view.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace lfd::server {

using Message = std::shared_ptr<const std::string>;

/// What a message is about; a client subscribes to some (views and events always, the robot's
/// synthesized voice only when it asks: ~90 kB per sentence to every dashboard otherwise).
enum Topic : unsigned { kViews = 1, kSpeechAudio = 2 };

class Subscription {
 public:
  explicit Subscription(size_t capacity, unsigned topics = kViews) : capacity_(capacity), topics_(topics) {}
  [[nodiscard]] bool wants(unsigned topic) const { return (topics_ & topic) != 0; }
  /// The next message, waiting up to `timeout`; null on timeout or once closed.
  Message pop(std::chrono::milliseconds timeout);
  /// The next message if one is queued (never waits); null otherwise or once closed.
  Message try_pop();
  /// Called (from the pushing thread, outside the queue's lock) when a message is queued or the
  /// subscription closes, once per wake-up: it is armed again by the next try_pop() that finds the
  /// queue empty. An asynchronous writer drains the queue from it; null: no callback.
  void set_notify(std::function<void()> f);
  /// Queue a message (never blocks). replaceable: may be dropped when the queue is full.
  void push(Message m, bool replaceable);
  void close();
  [[nodiscard]] bool closed() const;
  /// State frames dropped because the client was slow.
  [[nodiscard]] uint64_t dropped() const;
  [[nodiscard]] size_t queued() const;

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::pair<Message, bool>> q_;
  size_t capacity_;
  unsigned topics_;
  bool closed_ = false;
  uint64_t dropped_ = 0;
  bool armed_ = true;           // under mu_: the next push notifies
  std::mutex notify_mu_;        // held while notifying, so set_notify(nullptr) waits for a running call
  std::function<void()> notify_;
  void wake(bool was_armed);
};

class Hub {
 public:
  explicit Hub(size_t capacity = 64) : capacity_(capacity) {}
  /// A new client; `initial` is queued first (the current precision, trajectories, drawing).
  std::shared_ptr<Subscription> subscribe(const std::vector<Message>& initial = {}, unsigned topics = kViews);
  /// Send to every client subscribed to `topic` (subscriptions that are gone are forgotten).
  void publish(const Message& m, bool replaceable = false, unsigned topic = kViews);
  /// Clients subscribed to `topic`.
  [[nodiscard]] size_t clients(unsigned topic);
  void close_all();
  [[nodiscard]] size_t clients() { return clients(kViews); }

 private:
  std::mutex mu_;
  std::vector<std::weak_ptr<Subscription>> subs_;
  size_t capacity_;
};

inline Message make_message(std::string s) { return std::make_shared<const std::string>(std::move(s)); }

}  // namespace lfd::server
