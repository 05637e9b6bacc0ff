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

std::vector<fs::path>& candidates() {
  static std::vector<fs::path> dirs;
  return dirs;
}

std::string join_searched(const std::vector<std::string>& searched) {
  std::string out;
  for (std::size_t i = 0; i < searched.size(); ++i)
    out += (i == 0 ? "" : i + 1 == searched.size() ? " and " : ", ") + searched[i];
  return out;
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
  if (!candidates().empty()) {
    for (const fs::path& dir : candidates()) {
      if (holds_marker(dir)) return dir;
      searched.push_back(dir.string());
    }
    throw usage_error("cannot find the uampc data ({}): searched {}; set UAMPC_DATA_DIR to the directory holding {}",
                      kMarker, join_searched(searched), kMarker);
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

void set_data_dir_candidates(std::vector<fs::path> dirs) { candidates() = std::move(dirs); }

fs::path data_file(std::string_view name) { return data_dir() / name; }

}  // namespace uampc
