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

  // Whether the message already says that nothing was written (a run that stopped before
  // its outputs: interrupted, or statistics that are not finite). A caller that would add
  // where the outputs stand leaves such a message as it is; it asks this, never the text.
  bool states_nothing_written() const { return nothing_written_; }
  Error& stating_nothing_written() {
    nothing_written_ = true;
    return *this;
  }

 private:
  Kind kind_;
  bool nothing_written_ = false;
};

// An input a kernel (the solver, the robot loader) rejects. `subject` is the kernel's own
// name of that input ("Q", "R", "mu", "Sigma", "root", "tip", "locked", "chain",
// "track_width"), never a config key; `problem` is what is wrong with it, worded to follow
// the subject's name ("must be symmetric positive definite, but ..."); what() is the whole
// message as the kernel says it. A caller that knows which setting holds the input maps the
// subject to it and words the message from `problem`, without reading the text.
class InputError : public Error {
 public:
  InputError(std::string subject, std::string problem, const std::string& message)
      : Error(Kind::usage, message), subject_(std::move(subject)), problem_(std::move(problem)) {}
  // The usual form: "<subject> <problem>", after `context: ` when a context is given.
  static InputError about(std::string subject, std::string problem, const std::string& context = {}) {
    std::string message = (context.empty() ? "" : context + ": ") + subject + " " + problem;
    return InputError(std::move(subject), std::move(problem), message);
  }

  const std::string& subject() const { return subject_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string subject_;
  std::string problem_;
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
