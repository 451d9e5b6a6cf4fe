#include "lfd/server/package_files.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <system_error>

#include "lfd/error.hpp"

namespace lfd::server {

namespace fs = std::filesystem;

namespace {

const char* const kAccepted = "PACKAGE/PATH: a ROS package name (letters, digits, '_', '-') and a relative path of "
                              "letters, digits and '_', '-', '.', '+' without '..' or hidden parts, to a mesh or image "
                              "(.dae .stl .obj .mtl .png .jpg .jpeg .tga .tif .tiff)";

std::string content_type(std::string ext) {
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  static const std::map<std::string, std::string> types = {
      {".dae", "model/vnd.collada+xml"}, {".stl", "model/stl"},   {".obj", "model/obj"},    {".mtl", "model/mtl"},
      {".png", "image/png"},             {".jpg", "image/jpeg"},  {".jpeg", "image/jpeg"}, {".tga", "image/x-tga"},
      {".tif", "image/tiff"},            {".tiff", "image/tiff"}};
  const auto it = types.find(ext);
  return it == types.end() ? "" : it->second;
}

std::string percent_decoded(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '%') {
      out += s[i];
      continue;
    }
    if (i + 2 >= s.size() || !std::isxdigit(static_cast<unsigned char>(s[i + 1])) || !std::isxdigit(static_cast<unsigned char>(s[i + 2])))
      throw Error("a '%' in the mesh path is not followed by two hex digits", kAccepted);
    out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
    i += 2;
  }
  return out;
}

bool name_char(char c, bool path) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || (path && (c == '.' || c == '+'));
}

// The <name> of a package.xml (format 1-3), or "".
std::string package_name(const fs::path& manifest) {
  std::ifstream in(manifest);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  static const std::regex name(R"(<name>\s*([A-Za-z0-9_\-]+)\s*</name>)");
  std::smatch m;
  return std::regex_search(text, m, name) ? m[1].str() : "";
}

// rospack's crawl: a directory with a package.xml is a package (not searched further); else its
// subdirectories, down to `depth` levels.
std::optional<fs::path> crawl(const fs::path& dir, const std::string& name, int depth) {
  std::error_code ec;
  if (fs::is_regular_file(dir / "package.xml", ec)) {
    if (package_name(dir / "package.xml") == name) return dir;
    return std::nullopt;
  }
  if (depth == 0) return std::nullopt;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string leaf = it->path().filename().string();
    if (leaf.empty() || leaf[0] == '.' || !it->is_directory(ec)) continue;
    if (auto p = crawl(it->path(), name, depth - 1)) return p;
  }
  return std::nullopt;
}

}  // namespace

PackageFiles::PackageFiles(std::vector<fs::path> workspaces, std::vector<fs::path> shares)
    : workspaces_(std::move(workspaces)), shares_(std::move(shares)) {}

PackageFiles PackageFiles::from_environment() {
  std::vector<fs::path> workspaces, shares;
  if (const char* rpp = std::getenv("ROS_PACKAGE_PATH")) {
    std::stringstream s(rpp);
    for (std::string dir; std::getline(s, dir, ':');)
      if (!dir.empty()) workspaces.emplace_back(dir);
  }
  std::error_code ec;
  for (fs::directory_iterator it("/opt/ros", ec), end; !ec && it != end; it.increment(ec)) shares.push_back(it->path() / "share");
  shares.emplace_back("/usr/share");  // Debian's ROS packages
  return PackageFiles(std::move(workspaces), std::move(shares));
}

std::optional<fs::path> PackageFiles::find_package(const std::string& name) const {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (const auto it = found_.find(name); it != found_.end()) return it->second;
  }
  std::optional<fs::path> dir;
  for (const auto& w : workspaces_)
    if ((dir = crawl(w, name, 3))) break;
  std::error_code ec;
  for (size_t i = 0; !dir && i < shares_.size(); ++i)
    if (fs::is_regular_file(shares_[i] / name / "package.xml", ec) && package_name(shares_[i] / name / "package.xml") == name) dir = shares_[i] / name;
  if (!dir) return std::nullopt;
  std::lock_guard<std::mutex> lock(mu_);
  return found_.emplace(name, *dir).first->second;
}

std::optional<PackageFiles::File> PackageFiles::read(const std::string& rest, std::string* why) const {
  const std::string path = percent_decoded(rest);
  const size_t slash = path.find('/');
  if (slash == std::string::npos || slash == 0) throw Error("no package in '" + path.substr(0, 120) + "'", kAccepted);
  const std::string package = path.substr(0, slash);
  for (char c : package)
    if (!name_char(c, false)) throw Error("'" + package.substr(0, 80) + "' is not a ROS package name", kAccepted);
  fs::path relative;
  std::stringstream parts(path.substr(slash + 1));
  for (std::string part; std::getline(parts, part, '/');) {
    if (part.empty() || part[0] == '.') throw Error("the mesh path '" + path.substr(0, 120) + "' has an empty, hidden or '..' part", kAccepted);
    for (char c : part)
      if (!name_char(c, true)) throw Error("the mesh path '" + path.substr(0, 120) + "' has a character not accepted", kAccepted);
    relative /= part;
  }
  if (relative.empty() || path.back() == '/') throw Error("no file named in '" + path.substr(0, 120) + "'", kAccepted);
  const std::string type = content_type(relative.extension().string());
  if (type.empty()) throw Error("'" + relative.filename().string() + "' is not a mesh or an image", kAccepted);

  const auto dir = find_package(package);
  if (!dir) {
    *why = "no ROS package '" + package + "' (searched ROS_PACKAGE_PATH and ROS's share directories)";
    return std::nullopt;
  }
  std::error_code ec;
  const fs::path root = fs::canonical(*dir, ec);
  const fs::path file = ec ? fs::path() : fs::canonical(*dir / relative, ec);
  if (ec || !fs::is_regular_file(file, ec)) {
    *why = "no file '" + relative.string() + "' in the package " + package;
    return std::nullopt;
  }
  const auto [end, _] = std::mismatch(root.begin(), root.end(), file.begin(), file.end());
  if (end != root.end()) {  // a symbolic link out of the package
    *why = "no file '" + relative.string() + "' in the package " + package + " (it leads out of the package)";
    return std::nullopt;
  }
  const auto size = fs::file_size(file, ec);
  if (ec || size > kMaxBytes)
    throw Error("'" + relative.string() + "' is larger than " + std::to_string(kMaxBytes >> 20) + " MiB", "a mesh of at most 64 MiB");
  std::ifstream in(file, std::ios::binary);
  File f{type, std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>())};
  if (!in.good() && !in.eof()) {
    *why = "cannot read '" + relative.string() + "' in the package " + package;
    return std::nullopt;
  }
  return f;
}

}  // namespace lfd::server
