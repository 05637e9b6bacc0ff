#include "world/data_dir.hpp"

#include <cstdlib>
#include <string>
#include <system_error>
#include <vector>

#include "error.hpp"

namespace uampc {

namespace fs = std::filesystem;

namespace {

constexpr const char* kMarker = "fetch.urdf";

bool holds_marker(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / kMarker, ec);
}

}  // namespace

fs::path data_dir() {
  std::vector<std::string> searched;
  if (const char* env = std::getenv("UAMPC_DATA_DIR"); env && *env) {
    std::error_code ec;
    const fs::path dir = fs::absolute(env, ec).lexically_normal();
    if (holds_marker(dir)) return dir;
    throw usage_error(
        "cannot find the uampc data ({}): searched $UAMPC_DATA_DIR={}; point UAMPC_DATA_DIR at the "
        "directory holding {}, or unset it to use the one next to the executable",
        kMarker, dir.string(), kMarker);
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) {
    throw usage_error("cannot find the uampc data ({}): the executable's location is unknown "
                      "(/proc/self/exe: {}); set UAMPC_DATA_DIR to the directory holding {}",
                      kMarker, ec.message(), kMarker);
  }
  const fs::path bin = exe.parent_path();
  for (const fs::path& dir : {bin / "share/uampc", (bin / "../share/uampc").lexically_normal()}) {
    if (holds_marker(dir)) return dir;
    searched.push_back(dir.string());
  }
  throw usage_error("cannot find the uampc data ({}): searched {} and {}; set UAMPC_DATA_DIR to "
                    "the directory holding {}",
                    kMarker, searched[0], searched[1], kMarker);
}

fs::path data_file(std::string_view name) { return data_dir() / name; }

}  // namespace uampc
