#include "lfd/sim/camera.hpp"

#include <optional>

#include "lfd/objects.hpp"

#include <algorithm>
#include <random>

#include <kdl/treefksolverpos_recursive.hpp>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "lfd/error.hpp"

namespace lfd::sim {

namespace {
const char* kCameraFrame = "head_mount_kinect_rgb_optical_frame";
}  // namespace

Eigen::Isometry3d camera_pose(const RobotModel& model, double torso, const CameraOptions& opt) {
  const KDL::Tree tree = model.tree();  // a copy (KDL joints cache poses)
  KDL::JntArray q(tree.getNrOfJoints());
  for (const auto& [name, el] : tree.getSegments()) {
    const auto& j = GetTreeElementSegment(el).getJoint();
    const unsigned nr = GetTreeElementQNr(el);
    if (j.getName() == "torso_lift_joint") q(nr) = torso;
    if (j.getName() == "head_pan_joint") q(nr) = opt.head_pan;
    if (j.getName() == "head_tilt_joint") q(nr) = opt.head_tilt;
  }
  KDL::TreeFkSolverPos_recursive fk(tree);
  KDL::Frame f;
  if (fk.JntToCart(q, f, kCameraFrame) < 0)
    throw Error(std::string("the robot model has no camera frame '") + kCameraFrame + "'", "a PR2 URDF with the Kinect head mount");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = f.M(r, c);
  T.translation() = Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z());
  return T;
}

CameraView camera_view(const World& w) { return {&w.model(), w.options().torso, w.options().block_size, w.paper(), w.objects()}; }

cv::Mat render_head_camera(const World& w, const CameraOptions& opt, unsigned seed) { return render_head_camera(camera_view(w), opt, seed); }

cv::Mat render_head_camera(const CameraView& w, const CameraOptions& opt, unsigned seed) {
  const Eigen::Isometry3d cam = camera_pose(*w.model, w.torso, opt);
  const Eigen::Isometry3d to_cam = cam.inverse();
  cv::Mat img(opt.height, opt.width, CV_8UC3, cv::Scalar(90, 90, 90));  // the room
  auto project = [&](const Eigen::Vector3d& p_base, cv::Point2f& out) {
    const Eigen::Vector3d p = to_cam * p_base;
    if (p.z() < 0.05) return false;
    out = cv::Point2f(static_cast<float>(opt.fx * p.x() / p.z() + opt.cx), static_cast<float>(opt.fy * p.y() / p.z() + opt.cy));
    return true;
  };
  auto fill = [&](const std::vector<Eigen::Vector3d>& corners, const cv::Scalar& colour) {
    std::vector<cv::Point> pts;
    for (const auto& c : corners) {
      cv::Point2f p;
      if (!project(c, p)) return;
      pts.emplace_back(cvRound(p.x * 16), cvRound(p.y * 16));
    }
    cv::fillConvexPoly(img, pts, colour, cv::LINE_AA, 4);
  };
  const Paper& paper = w.paper;
  auto on_paper = [&](double x, double y, double z = 0) { return paper.pose * Eigen::Vector3d(x, y, z); };
  // Table, paper, grid lines.
  fill({on_paper(-0.15, -0.275), on_paper(-0.15, 0.525), on_paper(0.45, 0.525), on_paper(0.45, -0.275)}, cv::Scalar(60, 110, 150));
  const double H = paper.rows * paper.cell, W = paper.cols * paper.cell;
  fill({on_paper(0, 0), on_paper(0, W), on_paper(H, W), on_paper(H, 0)}, cv::Scalar(235, 240, 240));
  for (int r = 0; r <= paper.rows; ++r) {
    cv::Point2f a, b;
    if (project(on_paper(r * paper.cell, 0), a) && project(on_paper(r * paper.cell, W), b)) cv::line(img, a, b, cv::Scalar(170, 200, 170), 1, cv::LINE_AA);
  }
  for (int c = 0; c <= paper.cols; ++c) {
    cv::Point2f a, b;
    if (project(on_paper(0, c * paper.cell), a) && project(on_paper(H, c * paper.cell), b)) cv::line(img, a, b, cv::Scalar(170, 200, 170), 1, cv::LINE_AA);
  }
  // Blocks (their top faces) and tag boards: each marker image warped onto the board's projection.
  const Scene& objects = w.objects;
  const double bs = w.block_size;
  // Lower boards first: a higher board is nearer the camera and covers a lower one.
  std::vector<std::pair<double, std::string>> order;
  // A block carries the tag of its name (CameraOptions::tag_ids), or a third block the marker its name
  // says (marker_key), on the board height of a tag no block carries.
  auto tag_of = [&](const std::string& name) -> std::optional<std::pair<int, double>> {
    if (auto id = opt.tag_ids.find(name); id != opt.tag_ids.end())
      return std::pair{id->second, opt.tag_heights.count(name) ? opt.tag_heights.at(name) : 0.0};
    if (const auto m = marker_of_key(name)) return std::pair{*m, opt.unnamed_tag_height};
    return std::nullopt;
  };
  for (const auto& [name, T] : objects) {
    const auto tag = tag_of(name);
    order.emplace_back(tag ? tag->second : 0.0, name);
  }
  std::sort(order.begin(), order.end());
  for (const auto& [height, name] : order) {
    const Eigen::Isometry3d& T = objects.at(name);
    const cv::Scalar colour = name == "blue_block" ? cv::Scalar(200, 90, 30) : name == "green_block" ? cv::Scalar(60, 170, 60) : cv::Scalar(50, 50, 200);
    const double h = bs / 2;
    fill({T * Eigen::Vector3d(-h, -h, h), T * Eigen::Vector3d(h, -h, h), T * Eigen::Vector3d(h, h, h), T * Eigen::Vector3d(-h, h, h)}, colour);
    const auto carried = tag_of(name);
    if (!carried) continue;
    const int side = 240;
    cv::Mat marker, tag(side, side, CV_8UC1, cv::Scalar(255));
    cv::aruco::drawMarker(perception::marker_dictionary(), carried->first, side * 5 / 6, marker, 1);
    marker.copyTo(tag(cv::Rect(side / 12, side / 12, marker.cols, marker.rows)));  // white margin around it
    cv::Mat tag_bgr;
    cv::cvtColor(tag, tag_bgr, cv::COLOR_GRAY2BGR);
    // Board corners (with the white margin) TL, TR, BR, BL as seen with the marker's y up, x right.
    const double s = opt.tag_size * 6.0 / 5.0 / 2.0, z = h + height;
    const std::vector<Eigen::Vector3d> board = {T * Eigen::Vector3d(-s, s, z), T * Eigen::Vector3d(s, s, z),
                                                T * Eigen::Vector3d(s, -s, z), T * Eigen::Vector3d(-s, -s, z)};
    std::vector<cv::Point2f> dst(4);
    bool visible = true;
    for (int k = 0; k < 4; ++k) visible = visible && project(board[k], dst[k]);
    if (!visible) continue;
    const std::vector<cv::Point2f> src = {{0, 0}, {float(side), 0}, {float(side), float(side)}, {0, float(side)}};
    const cv::Mat H = cv::getPerspectiveTransform(src, dst);
    cv::Mat warped, mask;
    cv::warpPerspective(tag_bgr, warped, H, img.size(), cv::INTER_LINEAR);
    cv::warpPerspective(cv::Mat(side, side, CV_8UC1, cv::Scalar(255)), mask, H, img.size(), cv::INTER_LINEAR);
    warped.copyTo(img, mask > 128);
  }
  // Sensor noise.
  cv::Mat noise(img.size(), CV_16SC3);
  cv::RNG rng(seed + 1);
  rng.fill(noise, cv::RNG::NORMAL, 0, opt.noise_std);
  cv::Mat img16;
  img.convertTo(img16, CV_16SC3);
  img16 += noise;
  img16.convertTo(img, CV_8UC3);
  return img;
}

Scene perceive_blocks(const CameraView& v, const CameraOptions& opt, unsigned seed) {
  const Eigen::Vector3d up = v.paper.pose.linear().col(2);
  return detect_blocks(render_head_camera(v, opt, seed), camera_pose(*v.model, v.torso, opt), opt, v.block_size, up,
                       v.paper.pose.translation().dot(up));
}

Scene perceive_blocks(const World& w, const CameraOptions& opt, unsigned seed) { return perceive_blocks(camera_view(w), opt, seed); }

}  // namespace lfd::sim
