#pragma once
// The objects the teacher named at run time (lfd/objects.hpp), kept in the data directory as
// objects.json and put to use everywhere at once: the robot's scene (a Backend that renames every
// snapshot's named markers, so the session, the controller and the views all see "red_cup"), the
// command grammar (with the new subjects) and its version (a dictation started before a naming is
// made again, with the new JSGF, at its next audio). Thread-safe: the loop names, any thread reads.
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "lfd/backend.hpp"
#include "lfd/command.hpp"
#include "lfd/objects.hpp"

namespace lfd::server {

class NamedObjects {
 public:
  /// dir: the data directory (objects.json read from it: one that cannot be used is kept aside, see
  /// kept_aside()); configured: Config::objects; robot: the backend whose snapshots are renamed.
  NamedObjects(std::filesystem::path dir, std::map<std::string, std::vector<std::string>> configured, Backend& robot);
  ~NamedObjects();
  NamedObjects(const NamedObjects&) = delete;
  NamedObjects& operator=(const NamedObjects&) = delete;
  /// "objects.json: why" when the stored file could not be used at start (kept aside), else "".
  [[nodiscard]] const std::string& kept_aside() const { return kept_aside_; }

  /// The robot with named markers under their names (the one every part of the server uses).
  [[nodiscard]] Backend& backend() { return backend_; }
  [[nodiscard]] ObjectCatalog catalog() const;
  /// Configured and named objects (internal -> spoken): what a recogniser's grammar is built from.
  [[nodiscard]] std::map<std::string, std::vector<std::string>> objects() const { return catalog().objects(); }
  /// The command grammar with every named object.
  [[nodiscard]] std::shared_ptr<const CommandGrammar> grammar() const;
  /// Counts namings (0 at start).
  [[nodiscard]] long version() const;

  /// Name the marker at scene key `marker` ("marker_3") by `words` ("the red cup"): written to
  /// objects.json first (durably), then in use. Throws lfd::Error saying why (a name in use, a marker
  /// named already, the file not writable): then nothing changed.
  NamedObject name(const std::string& marker, const std::string& words);

 private:
  class Renaming;
  std::filesystem::path file_;
  std::string kept_aside_;
  mutable std::mutex mu_;
  ObjectCatalog catalog_;
  std::shared_ptr<const CommandGrammar> grammar_;
  long version_ = 0;
  std::unique_ptr<Renaming> renaming_;
  Backend& backend_;
};

}  // namespace lfd::server
