#pragma once
// A fake robot for session tests: its state is whatever the test sets; it records every command.
#include <deque>
#include <string>
#include <utility>
#include <vector>

#include "lfd/backend.hpp"

namespace lfd::test {

class FakeBackend final : public Backend {
 public:
  RobotSnapshot snapshot;
  std::vector<Eigen::VectorXd> torques;
  std::vector<BaseTwist> twists;
  std::vector<std::string> said;
  bool relaxed[2] = {false, false};
  int holds = 0;
  std::string relax_refusal;  // relax_arm's answer ("": relaxed)
  std::vector<std::string> faults;  // taken by take_faults

  FakeBackend() {
    snapshot.q = Eigen::VectorXd::Zero(RobotModel::kNq);
    snapshot.qd = Eigen::VectorXd::Zero(RobotModel::kNq);
  }
  [[nodiscard]] RobotSnapshot state() const override { return snapshot; }
  void command_torques(const Eigen::VectorXd& tau) override { torques.push_back(tau); }
  void command_joint_targets(const Eigen::VectorXd&, const Eigen::VectorXd&) override {}
  [[nodiscard]] std::string relax_arm(Hand h) override {
    if (relax_refusal.empty()) relaxed[static_cast<int>(h)] = true;
    return relax_refusal;
  }
  void hold_arm(Hand h) override {
    relaxed[static_cast<int>(h)] = false;
    ++holds;
  }
  void command_base(const BaseTwist& t, double) override { twists.push_back(t); }
  void say(const std::string& text) override { said.push_back(text); }
  [[nodiscard]] bool torque_controlled() const override { return true; }
  [[nodiscard]] std::vector<std::string> take_faults() override { return std::exchange(faults, {}); }
};

}  // namespace lfd::test
