#include "lfd/server/named_objects.hpp"

#include <cstdio>

#include "lfd/error.hpp"
#include "lfd/json.hpp"
#include "lfd/server/storage.hpp"
#include "lfd/skill.hpp"

namespace lfd::server {

using nlohmann::json;

// The robot as the rest of the server sees it: every snapshot's named markers under their names.
class NamedObjects::Renaming final : public Backend {
 public:
  Renaming(const NamedObjects& names, Backend& robot) : names_(names), robot_(robot) {}
  RobotSnapshot state() const override {
    RobotSnapshot s = robot_.state();
    std::lock_guard<std::mutex> lock(names_.mu_);
    if (!names_.catalog_.named().empty()) s.objects = names_.catalog_.rename(s.objects);
    return s;
  }
  void command_torques(const Eigen::VectorXd& tau) override { robot_.command_torques(tau); }
  void command_joint_targets(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) override { robot_.command_joint_targets(q, qd); }
  std::string relax_arm(Hand h) override { return robot_.relax_arm(h); }
  void hold_arm(Hand h) override { robot_.hold_arm(h); }
  void command_base(const BaseTwist& twist, double deadman) override { robot_.command_base(twist, deadman); }
  void say(const std::string& text) override { robot_.say(text); }
  bool torque_controlled() const override { return robot_.torque_controlled(); }
  std::vector<std::string> take_faults() override { return robot_.take_faults(); }

 private:
  const NamedObjects& names_;
  Backend& robot_;
};

NamedObjects::NamedObjects(std::filesystem::path dir, std::map<std::string, std::vector<std::string>> configured, Backend& robot)
    : file_(std::move(dir) / "objects.json"), catalog_(configured), renaming_(std::make_unique<Renaming>(*this, robot)), backend_(*renaming_) {
  std::error_code ec;
  if (std::filesystem::exists(file_, ec)) {
    try {
      catalog_ = ObjectCatalog::from_json(configured, parse_json(read_text_file(file_, 1 << 20)));
    } catch (const std::exception& e) {  // unparseable, a name in use, ...: kept aside, never fatal
      kept_aside_ = keep_file_aside(file_, e.what());
    }
  }
  grammar_ = std::make_shared<const CommandGrammar>(catalog_.objects());
}

NamedObjects::~NamedObjects() = default;

ObjectCatalog NamedObjects::catalog() const {
  std::lock_guard<std::mutex> lock(mu_);
  return catalog_;
}

std::shared_ptr<const CommandGrammar> NamedObjects::grammar() const {
  std::lock_guard<std::mutex> lock(mu_);
  return grammar_;
}

long NamedObjects::version() const {
  std::lock_guard<std::mutex> lock(mu_);
  return version_;
}

NamedObject NamedObjects::name(const std::string& marker, const std::string& words) {
  const auto id = marker_of_key(marker);
  if (!id) throw Error("'" + marker + "' is not a marker", "marker_<id>");
  ObjectCatalog next = catalog();
  const NamedObject named = next.name(*id, words);
  auto grammar = std::make_shared<const CommandGrammar>(next.objects());
  write_file_atomic(file_.string(), next.to_json().dump(2) + "\n");  // throws lfd::Error: nothing changed
  std::lock_guard<std::mutex> lock(mu_);
  catalog_ = std::move(next);
  grammar_ = std::move(grammar);
  ++version_;
  return named;
}

}  // namespace lfd::server
