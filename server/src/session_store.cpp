#include "lfd/server/session_store.hpp"

#include <cstdio>

#include "lfd/learn.hpp"

namespace lfd::server {

SessionStore::SessionStore(const std::string& dir, ControlLoop& loop, Say say) : storage_(dir), loop_(loop), say_(std::move(say)) {}

SessionStore::~SessionStore() { writer_.stop(); }

void SessionStore::attach(TeachingSession& session, const TaskSpacePool& pool, const LearnOptions& learn, Then then) {
  session_ = &session;
  restore(session, pool, learn);
  session.on_demonstration = [this, then](const Demonstration& d) {
    kept_.push_back(writer_.submit([this, d] { storage_.save_demonstration(d); }, [this, id = d.id](const std::string& why) {
      loop_.post([this, id, why] { session_->discard_demonstration(id, why); });
    }));
    if (then.demonstration) then.demonstration(d);
  };
  session.on_skill = [this, then](const Skill& s) {
    // The skill follows from the demonstrations (relearned at start-up); what only it holds, importance
    // labels and corrections, is lost at a restart if it cannot be stored: said, and in the state.
    writer_.submit([this, s] { storage_.save_skill(s); }, [this](const std::string& why) { say_("I could not store the skill: " + why); });
    if (then.skill) then.skill(s);
  };
  session.on_calibration = [this, then](const std::vector<Demonstration>& motions) {
    const std::string last = motions.empty() ? "" : motions.back().id;
    std::vector<Demonstration> stored;  // calibration.json keeps no samples: not copied (5-10 ms for six motions)
    for (const auto& m : motions) stored.push_back(without_samples(m));
    kept_.push_back(writer_.submit([this, stored = std::move(stored)] { storage_.save_calibration(stored); }, [this, last](const std::string& why) {
      if (last.empty()) say_("I could not remove the stored calibration: " + why);
      else loop_.post([this, last, why] { session_->discard_calibration_motion(last, why); });
    }));
    if (then.calibration) then.calibration(motions);
  };
  // A deletion is written like a demonstration (the request waits for it); if it fails the
  // demonstration comes back.
  session.on_delete_demonstration = [this, then](const Demonstration& d, size_t position) {
    kept_.push_back(writer_.submit([this, id = d.id] { storage_.remove_demonstration(id); }, [this, d, position](const std::string& why) {
      loop_.post([this, d, position, why] { session_->reinstate_demonstration(d, position, why); });
    }));
    if (then.deleted) then.deleted(d);
  };
  // Leaving one out (or taking it in) rewrites its file; if that fails the flag goes back.
  session.on_exclude_demonstration = [this, then](const Demonstration& d) {
    kept_.push_back(writer_.submit([this, d] { storage_.save_demonstration(d); }, [this, id = d.id, was = !d.excluded](const std::string& why) {
      loop_.post([this, id, was, why] { session_->revert_exclusion(id, was, why); });
    }));
    if (then.excluded) then.excluded(d);
  };
  session.on_forget = [this, then] {
    writer_.submit([this] { storage_.forget(); }, [this](const std::string& why) { say_("I could not remove the stored files: " + why); });
    if (then.forget) then.forget();
  };
}

void SessionStore::store_reproduction(nlohmann::json result) {
  writer_.submit([this, r = std::move(result)] { storage_.save_reproduction(r); },
                 [this](const std::string& why) { say_("I could not store the last reproduction: " + why); });
}

std::string SessionStore::wait(const Writes& writes) {
  std::string failed;
  for (const auto& w : writes)
    if (const std::string why = w.get(); failed.empty()) failed = why;
  if (!failed.empty()) loop_.run([] {});  // the undoing was queued before the write's result: it has run
  return failed;
}

void SessionStore::restore(TeachingSession& session, const TaskSpacePool& pool, const LearnOptions& configured) {
  SessionOptions so;
  Restored r = storage_.restore(pool, configured, so.n_points);
  for (const auto& k : r.kept_aside) say_("I did not use the stored file " + k + ".");
  restored_reproduction_ = std::move(r.last_reproduction);
  // The calibration first: every skill learned from here on uses its sigma_max.
  session.restore_calibration(std::move(r.calibration));
  LearnOptions learn = configured;
  learn.precision = session.precision_config();
  const std::vector<Demonstration> learned = learned_from(r.demonstrations);  // those not left out
  if (learned.empty()) {
    Skill empty = empty_skill(r.demonstrations.empty() ? pool : r.pool, learn);
    if (r.skill && r.skill->pool.names() == empty.pool.names()) empty.importance = r.skill->importance;  // the labels stay
    session.restore(std::move(empty), std::move(r.demonstrations), r.next_demonstration);
    return;
  }
  const Skill* previous = r.skill ? &*r.skill : nullptr;
  const TaskSpacePool& learned_with = r.pool;  // the skill's own (from before a naming), else `pool`
  Skill skill = empty_skill(learned_with, learn);
  try {
    skill = learn_skill(learned_with, learned, learn, previous);
  } catch (const std::exception& e) {
    try {  // the stored labels and corrections may be what does not fit: learn without them
      skill = learn_skill(learned_with, learned, learn, nullptr);
    } catch (const std::exception& e2) {
      std::fprintf(stderr, "lfd-server: the stored demonstrations do not learn together (%s): starting without a skill\n", e2.what());
    }
    std::fprintf(stderr, "lfd-server: the stored skill's labels do not apply (%s)\n", e.what());
  }
  session.restore(std::move(skill), std::move(r.demonstrations), r.next_demonstration);
}

}  // namespace lfd::server
