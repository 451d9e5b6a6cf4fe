#pragma once
// One error type for the whole core: what went wrong, and what would have been accepted.
#include <stdexcept>
#include <string>

namespace lfd {

class Error : public std::runtime_error {
 public:
  Error(std::string what, std::string accepted = {})
      : std::runtime_error(std::move(what)), accepted_(std::move(accepted)) {}
  /// What input would have been accepted ("" when there is nothing useful to say).
  [[nodiscard]] const std::string& accepted() const noexcept { return accepted_; }

 private:
  std::string accepted_;
};

}  // namespace lfd
