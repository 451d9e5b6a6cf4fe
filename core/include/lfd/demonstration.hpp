#pragma once
// Recorded demonstrations (thesis §5.3.3): 100 Hz samples of q and object poses, and on stop every
// task-space value resampled to a fixed number of points (1000 by default).
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "lfd/robot_model.hpp"
#include "lfd/task_space.hpp"

namespace lfd {

struct Sample {
  double t = 0;          // s since the start of the recording
  Eigen::VectorXd q;     // (kNq)
  Eigen::VectorXd qd;    // (kNq) or empty
  double torso = 0;      // m
  Scene objects;         // object poses seen at this time (may miss some)
};

struct Demonstration {
  std::string id;
  std::vector<Sample> samples;          // as recorded
  double duration = 0;                  // s
  std::vector<std::string> task_spaces; // column groups of `values`, in pool order
  Eigen::MatrixXd values;               // n_points x pool.total_dim(), equally spaced in time
  bool excluded = false;                // kept, but the skill is not learned from it (the teacher's choice)
};

/// Compute every task-space value of each sample (quaternion sign kept continuous from sample to
/// sample) and resample linearly to n_points. An object missing from a sample takes its nearest
/// sighting in time; an object never seen is an error naming it. At least two samples with increasing
/// times are needed.
[[nodiscard]] Demonstration make_demonstration(const std::string& id, const RobotModel& model, const TaskSpacePool& pool,
                                               std::vector<Sample> samples, int n_points = 1000);

/// The demonstration without its raw samples (what learning, calibration and calibration.json use:
/// copying it costs a small part of copying the samples with their scenes).
[[nodiscard]] Demonstration without_samples(const Demonstration& d);
/// The demonstrations a skill is learned from: those not excluded, without their samples, in order.
[[nodiscard]] std::vector<Demonstration> learned_from(const std::vector<Demonstration>& demos);

nlohmann::json to_json(const Demonstration& d);
/// Throws lfd::Error naming the missing or malformed field.
[[nodiscard]] Demonstration demonstration_from_json(const nlohmann::json& j);

// Eigen <-> JSON helpers shared by the serialisers.
nlohmann::json to_json(const Eigen::VectorXd& v);
nlohmann::json to_json(const Eigen::MatrixXd& m);  // array of rows
nlohmann::json pose_to_json(const Eigen::Isometry3d& T);  // [x, y, z, qw, qx, qy, qz]
[[nodiscard]] Eigen::VectorXd vector_from_json(const nlohmann::json& j, const std::string& what, long expected = -1);
[[nodiscard]] Eigen::MatrixXd matrix_from_json(const nlohmann::json& j, const std::string& what, long rows = -1, long cols = -1);
[[nodiscard]] Eigen::Isometry3d pose_from_json(const nlohmann::json& j, const std::string& what);

}  // namespace lfd
