#pragma once
// A test's scratch files: scratch_path("server-routes") is gtest's TempDir()/lfd-server-routes-PID, made
// fresh (anything left there removed) and removed again, with every sibling named after it ("...-web",
// "....log"), when the test that asked for it ends passing. A failing test's are kept, and named on
// stdout, to be looked at. (Each test left its directories behind before: hundreds piled up in /tmp.)
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <mutex>
#include <string>
#include <system_error>
#include <vector>

#include <gtest/gtest.h>

namespace lfd::test {

class ScratchCleaner : public ::testing::EmptyTestEventListener {
 public:
  void add(const std::filesystem::path& p) {
    const std::lock_guard<std::mutex> lock(mu_);
    paths_.push_back(p);
  }
  void OnTestEnd(const ::testing::TestInfo& info) override {
    std::vector<std::filesystem::path> paths;
    {
      const std::lock_guard<std::mutex> lock(mu_);
      paths.swap(paths_);
    }
    for (const auto& p : paths) {
      if (!info.result()->Passed()) {
        std::printf("kept the failed test's files: %s*\n", p.string().c_str());
        continue;
      }
      remove_with_siblings(p);
    }
  }
  // `p` and every entry of its directory whose name is p's followed by '-' or '.'.
  static void remove_with_siblings(const std::filesystem::path& p) {
    std::error_code ec;
    std::filesystem::remove_all(p, ec);
    const std::string name = p.filename().string();
    std::vector<std::filesystem::path> siblings;
    for (std::filesystem::directory_iterator it(p.parent_path(), ec), end; !ec && it != end; it.increment(ec)) {
      const std::string other = it->path().filename().string();
      if (other.size() > name.size() && other.compare(0, name.size(), name) == 0 && (other[name.size()] == '-' || other[name.size()] == '.'))
        siblings.push_back(it->path());
    }
    for (const auto& s : siblings) std::filesystem::remove_all(s, ec);
  }

 private:
  std::mutex mu_;
  std::vector<std::filesystem::path> paths_;
};

/// A fresh path for the running test's files (see above); nothing is created there.
inline std::filesystem::path scratch_path(const std::string& name) {
  // gtest owns (and deletes at exit) the listeners appended to it.
  static ScratchCleaner* const cleaner = [] {
    auto* c = new ScratchCleaner;
    ::testing::UnitTest::GetInstance()->listeners().Append(c);
    return c;
  }();
  const std::filesystem::path p = std::filesystem::path(::testing::TempDir()) / ("lfd-" + name + "-" + std::to_string(::getpid()));
  ScratchCleaner::remove_with_siblings(p);
  cleaner->add(p);
  return p;
}

}  // namespace lfd::test
