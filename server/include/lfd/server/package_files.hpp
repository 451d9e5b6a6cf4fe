#pragma once
// The files a robot's URDF references as package://PACKAGE/PATH (its meshes and their textures), found
// the way ROS1 finds packages: a directory with a package.xml whose <name> is PACKAGE, under one of the
// search directories (ROS_PACKAGE_PATH's entries, searched three levels deep as rospack does for a
// workspace's src/, then ROS's share/ directories, where an installed package is share/PACKAGE). The
// dashboard's 3D view asks for them through GET /api/v1/robot/meshes/PACKAGE/PATH.
//
// Only what a mesh needs is served: mesh and image files (by extension), regular files inside the
// package's directory once symbolic links are resolved, at most 64 MiB; a path with "..", an absolute
// one, a hidden component or a bad package name is refused with what is accepted.
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace lfd::server {

class PackageFiles {
 public:
  struct File {
    std::string content_type;  // model/vnd.collada+xml, model/stl, image/png, ...
    std::string bytes;
  };
  /// workspaces: searched for package.xml three levels deep; shares: PACKAGE directly below.
  PackageFiles(std::vector<std::filesystem::path> workspaces, std::vector<std::filesystem::path> shares);
  /// ROS_PACKAGE_PATH (colon-separated) as workspaces; /opt/ros/*/share and /usr/share as shares.
  [[nodiscard]] static PackageFiles from_environment();

  /// rest: "PACKAGE/PATH" (percent-encoded as in a URL). Throws lfd::Error when the request is not one
  /// that could be served (naming what is accepted); nullopt, with why set, when no such package or file.
  [[nodiscard]] std::optional<File> read(const std::string& rest, std::string* why) const;
  /// The package's directory, or nullopt.
  [[nodiscard]] std::optional<std::filesystem::path> find_package(const std::string& name) const;

  static constexpr size_t kMaxBytes = 64u << 20;

 private:
  std::vector<std::filesystem::path> workspaces_, shares_;
  mutable std::mutex mu_;
  mutable std::map<std::string, std::filesystem::path> found_;  // packages looked up so far
};

}  // namespace lfd::server
