#pragma once
// The server's data directory: the access token, one JSON file per demonstration, the skill, the
// sigma_max calibration (calibration.json; "forget everything" keeps it). Writes
// are atomic and durable (lfd::write_file_atomic: created 0600, fsync'd, renamed, directory fsync'd).
// A write that fails is reported to the caller (and the directory's state becomes "read-only: why"
// until a write of that kind of file succeeds again). At start-up every file that cannot be used (unparseable, wrong sizes,
// another task-space pool, not learnable) is kept aside as NAME.rejected with NAME.rejected.why, never
// fatal and never deleted. Thread-safe.
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lfd/demonstration.hpp"
#include "lfd/learn.hpp"
#include "lfd/skill.hpp"

namespace lfd::server {

struct Restored {
  std::vector<Demonstration> demonstrations;  // in id order, each learnable on its own
  std::optional<Skill> skill;                 // the stored skill (importance labels, corrections), if usable
  int next_demonstration = 1;                 // above every id ever used in the directory
  std::vector<std::string> kept_aside;        // "file: why" for every file put aside
  std::vector<Demonstration> calibration;     // the sigma_max calibration's random motions (§6.1), if usable
  nlohmann::json last_reproduction;           // the last reproduction's result (GET /reproductions/last), null if none
  // The pool of the skill and the demonstrations: the one restore() was given, or the stored skill's
  // when it was learned before an object was named (a part of the given pool's task spaces).
  TaskSpacePool pool;
};

/// The whole file, at most max_bytes (lfd::Error saying why not).
[[nodiscard]] std::string read_text_file(const std::filesystem::path& p, uintmax_t max_bytes);
/// A file that cannot be used, kept aside as NAME.rejected (or .rejected.2, ...) with the reason in
/// NAME.rejected.why, never deleted; returns "NAME: why" (also printed).
std::string keep_file_aside(const std::filesystem::path& p, const std::string& why);

class Storage {
 public:
  /// Creates the directory and demonstrations/ (0700) if needed; throws lfd::Error when it cannot.
  explicit Storage(std::filesystem::path dir);

  /// The access token: read from <dir>/token, or made (128 random bits, hex) and written 0600.
  std::string token();

  /// Store a demonstration as demonstrations/<id>.json; throws lfd::Error saying why it failed.
  void save_demonstration(const Demonstration& d);
  /// Store the skill as skill.json; throws lfd::Error saying why it failed.
  void save_skill(const Skill& s);
  /// Store the sigma_max calibration's motions as calibration.json (their task-space values; the raw
  /// samples are not needed to calibrate); an empty list removes the file. Throws lfd::Error saying why.
  void save_calibration(const std::vector<Demonstration>& motions);
  /// The last reproduction's result (last_reproduction.json), kept across restarts.
  void save_reproduction(const nlohmann::json& result);
  /// Remove one demonstration's file (a missing file is no error); throws lfd::Error saying why.
  void remove_demonstration(const std::string& id);
  /// Remove the skill and every demonstration (after "forget everything"); the rejected files stay.
  void forget();

  /// Read what is stored. n_points: the resampled length the session records. pool: the task spaces of
  /// the configured and named objects (see Restored::pool).
  Restored restore(const TaskSpacePool& pool, const LearnOptions& learn, int n_points);

  /// "ok", or "read-only: <why>" while the last write of any kind of file (demonstrations, the skill,
  /// the calibration, forgetting) failed.
  [[nodiscard]] std::string status() const;
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }

 private:
  void keep_aside(const std::filesystem::path& p, const std::string& why, Restored& r);
  template <class F>
  void write(const std::string& what, F&& f);

  std::filesystem::path dir_;
  mutable std::mutex mu_;
  std::map<std::string, std::string> failures_;  // kind of file -> why its last write failed
};

}  // namespace lfd::server
