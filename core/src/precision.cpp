#include "lfd/precision.hpp"

#include <algorithm>
#include <cmath>

#include "lfd/error.hpp"
#include "lfd/names.hpp"

namespace lfd {

namespace {
constexpr const char* kImportanceNames[] = {"none", "important", "very_important", "unimportant"};
}

const char* importance_name(Importance i) { return kImportanceNames[static_cast<int>(i)]; }
std::optional<Importance> importance_from_name(const std::string& s) {
  return find_by_name(s, {Importance::none, Importance::important, Importance::very_important, Importance::unimportant}, importance_name);
}

const char* selection_name(SelectionRule r) {
  switch (r) {
    case SelectionRule::inverse_variance: return "inverse_variance";
    case SelectionRule::leave_one_out: return "leave_one_out";
    case SelectionRule::thesis: break;
  }
  return "thesis";
}
SelectionRule selection_from_name(const std::string& s) {
  return by_name(s, {SelectionRule::thesis, SelectionRule::inverse_variance, SelectionRule::leave_one_out}, selection_name, "selection rule",
                 "thesis (§4.2, the default), inverse_variance or leave_one_out");
}

const char* correction_window_name(CorrectionWindow w) { return w == CorrectionWindow::adaptive ? "adaptive" : "fixed"; }
CorrectionWindow correction_window_from_name(const std::string& s) {
  return by_name(s, {CorrectionWindow::fixed, CorrectionWindow::adaptive}, correction_window_name, "correction window", "fixed (eq. 4.3, the default) or adaptive");
}

double importance_bias(Importance i, double p_max) {
  switch (i) {
    case Importance::important: return 0.5 * p_max;
    case Importance::very_important: return 0.75 * p_max;
    default: return 0.0;
  }
}

double precision_value(double sigma, double p_max, double sigma_max, Importance imp) {
  if (imp == Importance::unimportant) return 0.0;
  const double p_min = importance_bias(imp, p_max);
  if (sigma >= 0 && sigma < sigma_max) return std::min(p_max, p_max - p_max / sigma_max * sigma + p_min);
  return p_min;
}

Eigen::VectorXd precision_trajectory(const Eigen::VectorXd& sigma, const KindParams& kp, Importance imp) {
  Eigen::VectorXd p(sigma.size());
  for (int t = 0; t < sigma.size(); ++t) p[t] = precision_value(sigma[t], kp.p_max, kp.sigma_max, imp);
  return p;
}

std::vector<int> select(const TaskSpacePool& pool, const Selection& sel) {
  const bool is_hand = sel.subject == "right_hand" || sel.subject == "left_hand";
  std::vector<int> out;
  for (int i = 0; i < pool.size(); ++i) {
    const TaskSpace& ts = pool.spaces()[i];
    const bool subject = is_hand ? hand_name(ts.hand) == sel.subject : ts.object == sel.subject;
    if (!subject) continue;
    if (sel.kind) {
      TaskKind k = *sel.kind;
      if (!is_hand && k == TaskKind::position) k = TaskKind::relative_position;
      if (!is_hand && k == TaskKind::orientation) k = TaskKind::alignment;
      if (ts.kind != k) continue;
    }
    out.push_back(i);
  }
  if (out.empty()) {
    std::string subjects = "right_hand, left_hand";
    for (const auto& o : pool.objects()) subjects += ", " + o;
    throw Error("no task space matches '" + sel.subject + (sel.kind ? std::string(" ") + kind_name(*sel.kind) : "") + "'",
                "a subject of " + subjects + " with an optional scope position, orientation, relative_position, alignment, gripper");
  }
  return out;
}

}  // namespace lfd
