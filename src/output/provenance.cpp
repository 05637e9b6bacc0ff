#include "output/provenance.hpp"

#include <algorithm>
#include <atomic>
#include <ctime>
#include <exception>
#include <mutex>
#include <thread>

#include <Eigen/Core>
#include <fmt/format.h>
#include <mujoco/mujoco.h>
#include <openssl/crypto.h>
#include <sys/utsname.h>
#include <tinyxml.h>
#include <unistd.h>

#include "error.hpp"
#include "sha256.hpp"
#include "uampc/build_info.hpp"

namespace uampc {

std::string utc_time(std::chrono::system_clock::time_point t) {
  const auto since = t.time_since_epoch();
  const auto seconds = std::chrono::floor<std::chrono::seconds>(since);
  const auto millis = std::chrono::duration_cast<std::chrono::milliseconds>(since - seconds).count();
  const std::time_t tt = static_cast<std::time_t>(seconds.count());
  std::tm tm{};
  gmtime_r(&tt, &tm);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:03}Z", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                     tm.tm_hour, tm.tm_min, tm.tm_sec, millis);
}

std::string host_name() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0) return "unknown";
  return name;
}

std::string os_description() {
  struct utsname u {};
  if (::uname(&u) != 0) return "unknown";
  return fmt::format("{} {} {} {}", u.sysname, u.release, u.version, u.machine);
}

namespace {

std::string compiler() {
#if defined(__clang__)
  return fmt::format("Clang {}.{}.{}", __clang_major__, __clang_minor__, __clang_patchlevel__);
#elif defined(__GNUC__)
  return fmt::format("GCC {}.{}.{}", __GNUC__, __GNUC_MINOR__, __GNUC_PATCHLEVEL__);
#else
  return "unknown";
#endif
}

// MuJoCo's 222 is 2.2.2.
std::string mujoco_version(int v) { return fmt::format("{}.{}.{}", v / 100, v / 10 % 10, v % 10); }

std::string or_unknown(const char* v) { return v && *v ? std::string(v) : std::string("unknown"); }

}  // namespace

const BuildDescription& build_description() {
  static const BuildDescription d = [] {
    BuildDescription b;
    b.compiler = compiler();
    b.build_type = or_unknown(kBuildType);
    b.libraries = {
        {"eigen", fmt::format("{}.{}.{}", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION)},
        {"yaml-cpp", or_unknown(kYamlCppVersion)},
        {"fmt", fmt::format("{}.{}.{}", FMT_VERSION / 10000, FMT_VERSION / 100 % 100, FMT_VERSION % 100)},
        // The headers built against and the library loaded (they may differ).
        {"mujoco", fmt::format("{} (headers {})", mujoco_version(mj_version()), mujoco_version(mjVERSION_HEADER))},
        {"urdfdom", or_unknown(kUrdfdomVersion)},
        {"urdfdom_headers", or_unknown(kUrdfdomHeadersVersion)},
        {"tinyxml", fmt::format("{}.{}.{}", TIXML_MAJOR_VERSION, TIXML_MINOR_VERSION, TIXML_PATCH_VERSION)},
        {"openssl", fmt::format("{} (headers {})", OpenSSL_version(OPENSSL_VERSION), OPENSSL_VERSION_TEXT)},
    };
    return b;
  }();
  return d;
}

std::vector<FileDigest> digest_files(std::vector<std::pair<std::string, std::filesystem::path>> files, int threads) {
  std::sort(files.begin(), files.end());
  std::vector<FileDigest> out(files.size());
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  const auto work = [&] {
    for (std::size_t i; (i = next++) < files.size();) {
      try {
        out[i] = FileDigest{files[i].first, sha256_file(files[i].second)};
      } catch (...) {
        const std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        next = files.size();
      }
    }
  };
  unsigned n = threads > 0 ? static_cast<unsigned>(threads) : std::max(1u, std::thread::hardware_concurrency());
  n = static_cast<unsigned>(std::min<std::size_t>(n, (files.size() + 7) / 8));  // a thread per 8 files at most
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < n; ++k) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return out;
}

}  // namespace uampc
