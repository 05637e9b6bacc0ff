// Files appear complete or not at all: everything is written under a temporary name in
// the destination directory and renamed into place.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace uampc {

// Writes `content` to `file` atomically (temporary file + rename). Creates parent
// directories. Throws a run Error naming the file on failure.
void write_file_atomic(const std::filesystem::path& file, std::string_view content);

// A file written incrementally under a temporary name; commit() renames it into place,
// and the destructor removes the temporary when commit() was never called.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  std::ofstream& stream() { return out_; }
  void commit();

 private:
  std::filesystem::path target_, temp_;
  std::ofstream out_;
  bool committed_ = false;
};

// Creates `dir` if needed and checks that a file can be created in it; throws a usage
// Error naming the directory otherwise (before a run computes anything).
void check_writable_directory(const std::filesystem::path& dir);

// Shortest text that reads back to the same double ("nan" never appears: callers write
// an empty cell for undefined values through format_cell).
std::string format_double(double x);
std::string format_cell(double x);  // empty when not finite

}  // namespace uampc
