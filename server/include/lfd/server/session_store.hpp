#pragma once
// The teaching session kept in the data directory: what the session had is restored at start, and
// from then on everything it records is written as it happens, off the control loop's thread (the
// loop never waits for the disk). What cannot be written is undone, so memory never holds what the
// disk lost: a demonstration or a calibration motion is discarded on the loop (and said, by the
// session); the skill and a "forget" follow from the rest, so their failure is said. The requests that
// made a demonstration or a motion wait for its write (take, wait) and answer 507 when it failed.
#include <functional>
#include <future>
#include <string>
#include <vector>

#include "lfd/config.hpp"
#include "lfd/server/loop.hpp"
#include "lfd/server/storage.hpp"
#include "lfd/server/worker.hpp"
#include "lfd/session.hpp"

namespace lfd::server {

class SessionStore {
 public:
  using Writes = std::vector<std::shared_future<std::string>>;
  using Say = std::function<void(const std::string&)>;
  /// dir: the data directory (Storage: created if needed; lfd::Error when it cannot be). say: what the
  /// robot says about its storage (any thread).
  SessionStore(const std::string& dir, ControlLoop& loop, Say say);
  ~SessionStore();  // every queued write done first
  SessionStore(const SessionStore&) = delete;
  SessionStore& operator=(const SessionStore&) = delete;

  /// Give the session what the directory holds (files that cannot be used are kept aside, and said;
  /// the skill relearned from the demonstrations with the stored labels where they still apply), then
  /// keep what it records: its hooks on_demonstration, on_skill, on_calibration and on_forget are
  /// set to store and then call `then` (the same hook's caller-side work: events, versions).
  struct Then {
    std::function<void(const Demonstration&)> demonstration;
    std::function<void(const Skill&)> skill;
    std::function<void(const std::vector<Demonstration>&)> calibration;
    std::function<void()> forget;
    std::function<void(const Demonstration&)> deleted;
    std::function<void(const Demonstration&)> excluded;  // left out or taken in again (its flag)
  };
  void attach(TeachingSession& session, const TaskSpacePool& pool, const LearnOptions& learn, Then then);

  /// Loop thread: the writes of demonstrations and calibration motions queued since the last take
  /// (forget() drops them: what ticks stored is not a request's to wait for).
  Writes take() { return std::exchange(kept_, {}); }
  void forget_kept() { kept_.clear(); }
  /// Not on the loop thread: wait for writes; the first failure ("" none), after its undoing ran.
  std::string wait(const Writes& writes);

  [[nodiscard]] std::string token() { return storage_.token(); }
  /// Loop thread: keep the last reproduction's result (written off the loop; a failure is said).
  void store_reproduction(nlohmann::json result);
  /// The last reproduction's result found at start-up (null if none).
  [[nodiscard]] const nlohmann::json& restored_reproduction() const { return restored_reproduction_; }
  /// "ok" or "read-only: <why>" (Storage::status).
  [[nodiscard]] std::string status() const { return storage_.status(); }

 private:
  void restore(TeachingSession& session, const TaskSpacePool& pool, const LearnOptions& learn);

  Storage storage_;
  ControlLoop& loop_;
  Say say_;
  TeachingSession* session_ = nullptr;
  Writes kept_;          // loop thread
  nlohmann::json restored_reproduction_;
  SerialWorker writer_;  // last: destroyed first, after its queued writes (their undoing runs inline)
};

}  // namespace lfd::server
