// The one user-facing error type. Every message says what was wrong, where, and
// what would be accepted; the exit status follows from the kind.
#pragma once

#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace uampc {

class Error : public std::runtime_error {
 public:
  enum class Kind {
    usage,  // bad command line, config or input file: exit status 2
    run,    // a run that started and failed: exit status 1
  };

  Error(Kind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}

  Kind kind() const { return kind_; }
  int exit_status() const { return kind_ == Kind::usage ? 2 : 1; }

 private:
  Kind kind_;
};

// Shorthands: usage_error("{}: robot.tip '{}' is not a link of the URDF", file, tip)
template <typename... Args>
Error usage_error(fmt::format_string<Args...> f, Args&&... args) {
  return Error(Error::Kind::usage, fmt::format(f, std::forward<Args>(args)...));
}
template <typename... Args>
Error run_error(fmt::format_string<Args...> f, Args&&... args) {
  return Error(Error::Kind::run, fmt::format(f, std::forward<Args>(args)...));
}

}  // namespace uampc
