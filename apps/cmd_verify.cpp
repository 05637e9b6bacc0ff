// uampc verify OUT: the output directory of a run against the digests its manifest recorded.
#include <iostream>

#include "commands.hpp"
#include "error.hpp"
#include "output/verify.hpp"

namespace uampc::app {

namespace {

struct VerifyArgs {
  std::string dir;
  int threads = 0;
};

int verify(const VerifyArgs& a) {
  if (a.threads < 0) throw usage_error("--threads must be >= 1 (or 0 for all cores), got {}", a.threads);
  const Verification v = verify_outputs(a.dir, a.threads);
  std::cout << format_verification(a.dir, v);
  return v.ok() ? 0 : 1;
}

}  // namespace

Command add_verify(CLI::App& root) {
  auto args = std::make_shared<VerifyArgs>();
  auto* sub = root.add_subcommand(
      "verify",
      "Check a run's output directory against the SHA-256 digests its manifest.yaml recorded: names each file "
      "changed, missing or extra (exit 1) or says that all match (exit 0); exit 2 for a directory that is no "
      "run's output or whose manifest holds no digests (an older uampc's)");
  sub->add_option("dir", args->dir, "Output directory of uampc run or uampc merge")->required();
  sub->add_option("--threads", args->threads, "Threads reading the files (default: all cores)");
  return {sub, [args] { return verify(*args); }};
}

}  // namespace uampc::app
