// The URDF's package:// files (GET /api/v1/robot/meshes/PACKAGE/PATH) without sockets: packages found
// as rospack finds them (by package.xml's <name>, in a workspace's nested folders, or in a share
// directory), the file's bytes and media type, and every request that could reach another file refused.
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>

#include "lfd/error.hpp"
#include "lfd/server/package_files.hpp"

using namespace lfd;
using namespace lfd::server;
namespace fs = std::filesystem;

namespace {
struct Tree {
  fs::path p = fs::temp_directory_path() / ("lfd-packages-" + std::to_string(::getpid()) + "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  Tree() {
    fs::remove_all(p);
    // A catkin workspace: src/pr2_common/pr2_description (a metapackage's checkout), and a package whose
    // folder is not named after it.
    package(p / "ws/src/pr2_common/pr2_description", "pr2_description");
    write(p / "ws/src/pr2_common/pr2_description/meshes/base_v0/base.dae", "<COLLADA/>");
    write(p / "ws/src/pr2_common/pr2_description/meshes/palm.stl", std::string("solid palm\x00\x01\x02", 13));
    write(p / "ws/src/pr2_common/pr2_description/meshes/notes.txt", "not a mesh");
    package(p / "ws/src/checkout", "gripper_meshes");
    write(p / "ws/src/checkout/finger.STL", "solid finger");
    // An installed package: share/PACKAGE.
    package(p / "share/table_description", "table_description");
    write(p / "share/table_description/top.png", "\x89PNG");
    write(p / "outside.stl", "secret");
    fs::create_symlink(p / "outside.stl", p / "share/table_description/link.stl");
  }
  ~Tree() { fs::remove_all(p); }
  static void write(const fs::path& f, const std::string& text) {
    fs::create_directories(f.parent_path());
    std::ofstream(f, std::ios::binary) << text;
  }
  static void package(const fs::path& dir, const std::string& name) {
    write(dir / "package.xml", "<?xml version=\"1.0\"?>\n<package format=\"2\">\n  <name> " + name + " </name>\n  <version>1.0.0</version>\n</package>\n");
  }
  [[nodiscard]] PackageFiles files() const { return PackageFiles({p / "ws"}, {p / "share"}); }
};
}  // namespace

TEST(PackageFiles, FindsPackagesAsRospackDoesAndServesTheirMeshes) {
  Tree t;
  const PackageFiles pf = t.files();
  std::string why;
  const auto dae = pf.read("pr2_description/meshes/base_v0/base.dae", &why);
  ASSERT_TRUE(dae) << why;
  EXPECT_EQ(dae->content_type, "model/vnd.collada+xml");
  EXPECT_EQ(dae->bytes, "<COLLADA/>");
  const auto stl = pf.read("pr2_description/meshes/palm%2Estl", &why);  // percent-encoded as in a URL
  ASSERT_TRUE(stl) << why;
  EXPECT_EQ(stl->content_type, "model/stl");
  EXPECT_EQ(stl->bytes, std::string("solid palm\x00\x01\x02", 13));  // bytes, not text
  // By its package.xml's <name>, not its folder's name; the extension in any case.
  ASSERT_TRUE(pf.read("gripper_meshes/finger.STL", &why)) << why;
  EXPECT_FALSE(pf.read("checkout/finger.STL", &why));
  EXPECT_NE(why.find("no ROS package 'checkout'"), std::string::npos) << why;
  const auto png = pf.read("table_description/top.png", &why);
  ASSERT_TRUE(png) << why;
  EXPECT_EQ(png->content_type, "image/png");
  EXPECT_EQ(pf.find_package("table_description"), t.p / "share/table_description");
}

TEST(PackageFiles, AnUnknownPackageOrFileIsNotFoundWithTheReason) {
  Tree t;
  const PackageFiles pf = t.files();
  std::string why;
  EXPECT_FALSE(pf.read("pr2_gripper/meshes/palm.stl", &why));
  EXPECT_NE(why.find("no ROS package 'pr2_gripper'"), std::string::npos) << why;
  EXPECT_FALSE(pf.read("pr2_description/meshes/elbow.stl", &why));
  EXPECT_NE(why.find("no file 'meshes/elbow.stl' in the package pr2_description"), std::string::npos) << why;
  // A symbolic link inside the package that leads out of it.
  EXPECT_FALSE(pf.read("table_description/link.stl", &why));
  EXPECT_NE(why.find("leads out of the package"), std::string::npos) << why;
  // Nothing to search: nothing found (a robot without meshes on this machine).
  EXPECT_FALSE(PackageFiles({}, {}).read("pr2_description/meshes/palm.stl", &why));
}

TEST(PackageFiles, ARequestThatCouldReachAnotherFileIsRefusedWithWhatIsAccepted) {
  Tree t;
  const PackageFiles pf = t.files();
  std::string why;
  for (const char* bad : {"../outside.stl", "pr2_description/../../outside.stl", "pr2_description/meshes/..%2F..%2Fpalm.stl",
                          "pr2_description/.hidden/x.stl", "pr2_description//palm.stl", "/etc/passwd", "pr2_description",
                          "pr2_description/", "pr2_description/meshes/", "pr2_description/meshes/notes.txt", "pr2 description/x.stl",
                          "pr2_description/meshes/palm.stl%", "pr2_description/meshes/p%zzalm.stl", "pr2_description/meshes/pa\\lm.stl",
                          "pr2_description/meshes/palm.stl%00.png"}) {
    try {
      (void)pf.read(bad, &why);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.accepted()).find("PACKAGE/PATH"), std::string::npos) << bad << ": " << e.what();
    }
  }
}

TEST(PackageFiles, AFileLargerThanAMeshIsRefused) {
  Tree t;
  const fs::path big = t.p / "share/table_description/big.stl";
  std::ofstream(big).put('x');
  fs::resize_file(big, PackageFiles::kMaxBytes + 1);  // sparse: nothing written
  std::string why;
  try {
    (void)t.files().read("table_description/big.stl", &why);
    ADD_FAILURE() << "a file over 64 MiB was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("larger than 64 MiB"), std::string::npos) << e.what();
  }
}
