// Files appear complete or not at all: everything is written under a temporary name in
// the destination directory and renamed into place.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "error.hpp"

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

// The first key of every manifest.yaml uampc writes, `format: uampc-output 2`: what marks a
// directory as uampc's output (docs/outputs.md). 2: the manifest holds the provenance and
// the digests of the outputs (`outputs`, what `uampc verify` checks).
inline constexpr std::string_view kManifestFormat = "uampc-output 2";

// The figures scripts/figures.py draws into an output directory unless told otherwise
// (table1.png, distributions.png, fig3_*.png).
bool is_figure_name(const std::string& name);

// A manifest's text split at its last key, `outputs` (format 2 on): the head, for yaml-cpp,
// and the lines of the `outputs` map, read one by one (manifest_outputs), since a large run
// lists ~100,000 files there, which yaml-cpp takes many seconds to read.
struct ManifestText {
  std::string head;                  // everything before the line `outputs:`
  bool has_outputs = false;          // that line is there
  int outputs_line = 0;              // its line number (1-based)
  std::vector<std::string> outputs;  // the lines after it
};
ManifestText split_manifest(std::string text);
// The file name and digest of each line of `m.outputs` (`  NAME: DIGEST`, NAME as
// yaml-cpp emits a key: plain, or quoted when it must be), in order. Throws a usage Error
// naming `file`, the line and what is accepted when a line is of another form.
std::vector<std::pair<std::string, std::string>> manifest_outputs(const ManifestText& m,
                                                                  const std::filesystem::path& file);

// True when `file` is a manifest uampc wrote: YAML whose `format` is `uampc-output N`, or,
// from a version before that key, a `uampc: {version, git_revision}` map with `command`
// run or merge and `resolved_config`.
bool is_uampc_manifest(const std::filesystem::path& file);

// The entries of the directory `dir` (none when it does not exist) that uampc did not
// write, sorted, as `notes.txt` or `steps/notes.txt`. uampc's are: a manifest.yaml
// is_uampc_manifest accepts and beside it the other files of kOutputFiles and the figures
// of scripts/figures.py (table1.png, distributions.png, fig3_*.png); steps/ holding
// per-step files; shards/ and logs/ (kept by publish(), their contents not looked at);
// and the temporaries `.X.tmp.PID.N` of those files.
std::vector<std::string> foreign_entries(const std::filesystem::path& dir);

// A run's output directory as one unit. Holds a lock on `<parent>/.<name>.lock` for its
// lifetime (exclusive for `replace`, shared for `shared` so that parallel shards share
// the directory) and removes the stale temporaries of dead processes.
//  - replace: every file is written into dir(), a fresh staging directory beside the
//    target (`<parent>/.<name>.staging.<pid>.<n>`, created by this object: a directory of
//    that name left by an earlier process with the same PID is never taken over, another
//    n is chosen); publish() makes it the target in one
//    rename, or one atomic exchange when the target exists (its `shards/` carried over,
//    the old contents removed). Without publish() the staging directory is removed and
//    the target is left as it was.
//  - shared: dir() is the target itself (created if needed); files go in one at a time.
// In either mode an existing directory holding anything uampc did not write
// (foreign_entries) is refused with a usage Error before anything is created beside it,
// and publish() checks again before it replaces the target (a run Error then). A
// target that is a symbolic link is followed: the lock, staging, exchange and beside()
// are beside the directory it names (so every rename stays on one filesystem), and the
// link stays; a link to nothing is a usage Error.
// A second run that cannot take the lock gets a run Error naming the directory.
class OutputDirectory {
 public:
  enum class Mode { replace, shared };
  OutputDirectory(std::filesystem::path target, Mode mode);
  ~OutputDirectory();
  OutputDirectory(const OutputDirectory&) = delete;
  OutputDirectory& operator=(const OutputDirectory&) = delete;
  const std::filesystem::path& target() const { return target_; }
  const std::filesystem::path& dir() const { return mode_ == Mode::replace ? staging_ : target_; }
  // A subdirectory of the target that publish() carries into the new outputs when they
  // hold none of their own; shards/ and logs/ always are, `merge` adds steps/ when its
  // shards wrote per-step files there.
  void carry(std::string subdirectory) { carried_.push_back(std::move(subdirectory)); }
  // A directory elsewhere on the same filesystem that publish() moves into the new outputs
  // as `subdirectory` (a run's per-step files, kept with its pieces), unless they hold one
  // of their own; it is moved back when publishing fails.
  void bring(std::filesystem::path from, std::string subdirectory) {
    brought_.emplace_back(std::move(from), std::move(subdirectory));
  }
  // The files publish() will make the outputs, each by its name under the output directory
  // ('/'-separated: table.csv, steps/...) and where it lies now: every file written into
  // dir() and every file of the directories it brings or carries in, but none under
  // shards/ or logs/ (shard results and the scheduler's logs, written by other processes
  // and, for logs, still being written). Sorted by name.
  std::vector<std::pair<std::string, std::filesystem::path>> files_to_publish() const;
  // Publishes the staging directory. When it throws, every directory it moved (brought or
  // carried) is back where it was, and the target is as it was.
  void publish();
  // A hidden path beside the target, `<parent>/.<name>.<what>`, under the same lock (the
  // finished jobs an unsharded run keeps for --resume are `beside("pieces")`).
  std::filesystem::path beside(std::string_view what) const;

 private:
  // Throws an Error of `kind` naming the first entries of the target that uampc did not write.
  void refuse_foreign(Error::Kind kind, std::string_view refusal) const;
  void release_lock();
  std::filesystem::path target_;  // as given, for messages
  std::filesystem::path place_;   // the absolute path of the directory, a link followed
  std::filesystem::path parent_, lock_, staging_;
  Mode mode_;
  int lock_fd_ = -1;
  bool published_ = false;
  bool keep_staging_ = false;  // it holds a moved directory that could not be put back
  std::vector<std::string> carried_{"shards", "logs"};
  std::vector<std::pair<std::filesystem::path, std::string>> brought_;
};

// Puts the directory `fresh` in the place of the existing directory `target` (same
// parent) in one atomic step (renameat2 RENAME_EXCHANGE; `fresh` then holds the old
// contents, for the caller to remove). Where the filesystem cannot exchange (EINVAL,
// ENOSYS, EOPNOTSUPP) it falls back to replace_by_renames. Throws a run Error naming
// `shown` on failure, leaving `target` as it was.
void exchange_directories(const std::filesystem::path& fresh, const std::filesystem::path& target,
                          const std::filesystem::path& shown);
// The fallback: renames `target` to a staging name beside it, `fresh` to `target` (putting
// the old directory back if that fails), and removes the old directory. For a moment
// `target` does not exist; the caller holds the output lock, so no other uampc run sees it.
void replace_by_renames(const std::filesystem::path& fresh, const std::filesystem::path& target,
                        const std::filesystem::path& shown);

// True when `pid` names a live process (or one we may not signal).
bool process_alive(long pid);

// Removes, in `dir`, `dir/steps` and `dir/shards`, the temporaries `.X.tmp.PID.N` of
// processes that are no longer alive, and beside `dir` its staging directories
// `.<name>.staging.PID.N` of dead processes, after moving back into `dir` the shards/ and
// logs/ such a directory carried (a process killed while publishing); one that still holds
// either stays. A name whose PID is not a process ID (more digits than a pid_t holds) is
// no name of uampc's. Returns how many entries were removed.
int remove_stale_temporaries(const std::filesystem::path& dir);

// This process's command line, argument by argument (from /proc/self/cmdline).
std::vector<std::string> command_line();

// Shortest text that reads back to the same double ("nan" never appears: callers write
// an empty cell for undefined values through format_cell).
std::string format_double(double x);
std::string format_cell(double x);  // empty when not finite

}  // namespace uampc
