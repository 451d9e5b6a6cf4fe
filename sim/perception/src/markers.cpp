#include "lfd/perception/markers.hpp"

#include "lfd/objects.hpp"

#include <cmath>
#include <vector>

namespace lfd::perception {

cv::Ptr<cv::aruco::Dictionary> marker_dictionary() { return cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50); }

std::map<std::string, Eigen::Isometry3d> detect_blocks(const cv::Mat& image, const Eigen::Isometry3d& camera, const CameraOptions& opt, double block_size,
                    const Eigen::Vector3d& up, double table_height) {
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;
  auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  cv::aruco::detectMarkers(image, marker_dictionary(), corners, ids, params);
  std::map<std::string, Eigen::Isometry3d> out;
  // A small marker seen at a slant has two plausible PnP poses (the planar ambiguity), which tilts
  // estimatePoseSingleMarkers' answer by tens of degrees and moves its centre by centimetres here.
  // The blocks stand on the table and the boards sit at a known height, so each detected corner is
  // instead cast as a ray from the camera onto the board's plane: centre and yaw follow exactly.
  double board_height = 0;
  auto on_plane = [&](const cv::Point2f& px, Eigen::Vector3d& p) {
    const Eigen::Vector3d ray = camera.linear() * Eigen::Vector3d((px.x - opt.cx) / opt.fx, (px.y - opt.cy) / opt.fy, 1.0);
    const double denom = ray.dot(up);
    if (std::abs(denom) < 1e-9) return false;
    const double s = (board_height - camera.translation().dot(up)) / denom;
    if (s <= 0) return false;
    p = camera.translation() + s * ray;
    return true;
  };
  for (size_t k = 0; k < ids.size(); ++k) {
    std::vector<std::pair<std::string, double>> carriers;  // the blocks with this tag, and their boards' heights
    bool known = false;
    for (const auto& [name, id] : opt.tag_ids) {
      if (id != ids[k]) continue;
      known = true;
      if (opt.tag_heights.count(name)) carriers.emplace_back(name, opt.tag_heights.at(name));
    }
    if (!known && opt.report_unnamed) carriers.emplace_back(marker_key(ids[k]), opt.unnamed_tag_height);
    for (const auto& [name, tag_height] : carriers) {
      board_height = table_height + block_size + tag_height;
      Eigen::Vector3d c[4];
      bool ok = true;
      for (int i = 0; i < 4; ++i) ok = ok && on_plane(corners[k][i], c[i]);
      if (!ok) continue;
      // Corners TL, TR, BR, BL: the marker's x axis runs TL->TR and BL->BR.
      Eigen::Vector3d x = (c[1] - c[0]) + (c[2] - c[3]);
      x -= x.dot(up) * up;
      if (x.norm() < 1e-6) continue;
      x.normalize();
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear().col(0) = x;
      T.linear().col(1) = up.cross(x);
      T.linear().col(2) = up;
      T.translation() = 0.25 * (c[0] + c[1] + c[2] + c[3]) - up * (block_size / 2 + tag_height);
      out[name] = T;
    }
  }
  return out;
}

}  // namespace lfd::perception
