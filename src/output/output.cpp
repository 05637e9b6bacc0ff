#include "output/output.hpp"

#include <atomic>
#include <cmath>
#include <system_error>

#include <fmt/format.h>
#include <unistd.h>

#include "error.hpp"

namespace uampc {

namespace {

std::filesystem::path temp_name(const std::filesystem::path& target) {
  static std::atomic<unsigned> counter{0};
  return target.parent_path() /
         fmt::format(".{}.tmp.{}.{}", target.filename().string(), ::getpid(), counter++);
}

void make_parent(const std::filesystem::path& file) {
  const auto parent = file.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) throw run_error("cannot create directory {}: {}", parent.string(), ec.message());
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  make_parent(target_);
  temp_ = temp_name(target_);
  out_.open(temp_, std::ios::binary | std::ios::trunc);
  if (!out_) throw run_error("cannot write {}", temp_.string());
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
  }
}

void AtomicFile::commit() {
  out_.flush();
  if (!out_) throw run_error("writing {} failed", target_.string());
  out_.close();
  std::error_code ec;
  std::filesystem::rename(temp_, target_, ec);
  if (ec) throw run_error("cannot rename {} to {}: {}", temp_.string(), target_.string(), ec.message());
  committed_ = true;
}

void write_file_atomic(const std::filesystem::path& file, std::string_view content) {
  AtomicFile f(file);
  f.stream().write(content.data(), static_cast<std::streamsize>(content.size()));
  f.commit();
}

void check_writable_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw usage_error("output directory {}: cannot create it: {}", dir.string(),
                      ec ? ec.message() : std::string("a file of that name exists"));
  const auto probe = temp_name(dir / "probe");
  {
    std::ofstream f(probe);
    if (!f) throw usage_error("output directory {}: cannot write there (permission denied?)", dir.string());
  }
  std::filesystem::remove(probe, ec);
}

std::string format_double(double x) { return fmt::format("{}", x); }

std::string format_cell(double x) { return std::isfinite(x) ? fmt::format("{}", x) : std::string(); }

}  // namespace uampc
