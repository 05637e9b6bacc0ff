#include "output/output.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <limits>
#include <system_error>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <sstream>

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include "error.hpp"
#include "output/names.hpp"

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

std::atomic<unsigned> g_staging_counter{0};

// A staging name beside `place`, `<parent>/.<name>.staging.<pid>.<n>`, that nothing holds
// yet. An entry of that name may be left by an earlier process that had this PID (PIDs
// are reused) and died: it is never taken over, the next n is tried.
std::filesystem::path unused_staging_name(const std::filesystem::path& place) {
  for (;;) {
    auto name = place.parent_path() / fmt::format(".{}.staging.{}.{}", place.filename().string(), ::getpid(),
                                                  g_staging_counter++);
    std::error_code ec;
    if (std::filesystem::symlink_status(name, ec).type() == std::filesystem::file_type::not_found) return name;
  }
}

// The PID of a name `<prefix><PID>.<N>`, or nothing when the name is not of that form.
std::optional<long> pid_after(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
  const std::string rest = name.substr(prefix.size());
  const auto dot = rest.find('.');
  if (dot == 0 || dot == std::string::npos || dot + 1 == rest.size()) return std::nullopt;
  for (std::size_t i = 0; i < rest.size(); ++i)
    if (i != dot && (rest[i] < '0' || rest[i] > '9')) return std::nullopt;
  // Digits that are no process ID (beyond what a pid_t holds) make the name no name of ours.
  long pid = 0;
  const auto [end, err] = std::from_chars(rest.data(), rest.data() + dot, pid);
  if (err != std::errc() || end != rest.data() + dot || pid > std::numeric_limits<pid_t>::max()) return std::nullopt;
  return pid;
}

// `.X.tmp.PID.N` (AtomicFile's temporaries): the PID.
std::optional<long> temp_pid(const std::string& name) {
  if (name.empty() || name[0] != '.') return std::nullopt;
  const auto at = name.rfind(".tmp.");
  if (at == std::string::npos || at == 0) return std::nullopt;
  return pid_after(name.substr(at), ".tmp.");
}

// `.X.tmp.PID.N`: X, the file it will be; empty for any other name.
std::string temp_of(const std::string& name) {
  return temp_pid(name) ? name.substr(1, name.rfind(".tmp.") - 1) : std::string();
}

std::filesystem::file_type type_of(const std::filesystem::directory_entry& entry) {
  std::error_code ec;
  return entry.symlink_status(ec).type();
}

std::filesystem::path absolute_dir(const std::filesystem::path& p) {
  std::error_code ec;
  auto a = std::filesystem::absolute(p, ec).lexically_normal();
  if (ec) a = p.lexically_normal();
  if (a.filename().empty()) a = a.parent_path();
  return a;
}

}  // namespace

// Drawn from an output directory's files, so stale once they are replaced, and replaced
// with them.
bool is_figure_name(const std::string& name) {
  return name == "table1.png" || name == "distributions.png" ||
         (name.size() > 9 && name.rfind("fig3_", 0) == 0 && name.compare(name.size() - 4, 4, ".png") == 0);
}

bool process_alive(long pid) {
  if (pid <= 0) return true;  // never take a name we cannot read for a dead process's
  if (pid == static_cast<long>(::getpid())) return true;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

namespace {

// Before a dead process's staging directory `stale` is removed, what it carried from the
// target `place` (shards/, logs/: killed between those moves and the exchange) goes back
// into `place`. False when something carried is left in it (`place` holds its own of that
// name, or the move fails): the directory then stays.
bool return_carried(const std::filesystem::path& stale, const std::filesystem::path& place) {
  bool all = true;
  for (const char* keep : {"shards", "logs"}) {
    std::error_code ec;
    if (!std::filesystem::is_directory(stale / keep, ec)) continue;
    if (std::filesystem::is_directory(place, ec) && !std::filesystem::exists(place / keep, ec)) {
      std::filesystem::rename(stale / keep, place / keep, ec);
      if (!ec) continue;
    }
    all = false;
  }
  return all;
}

}  // namespace

int remove_stale_temporaries(const std::filesystem::path& dir) {
  int removed = 0;
  std::error_code ec;
  const auto abs = absolute_dir(dir);
  for (const auto& sub : {abs, abs / "steps", abs / "shards"}) {
    if (!std::filesystem::is_directory(sub, ec)) continue;
    for (const auto& entry : std::filesystem::directory_iterator(sub, ec)) {
      const auto pid = temp_pid(entry.path().filename().string());
      if (pid && !process_alive(*pid) && std::filesystem::remove(entry.path(), ec)) ++removed;
    }
  }
  const std::string prefix = fmt::format(".{}.staging.", abs.filename().string());
  if (std::filesystem::is_directory(abs.parent_path(), ec)) {
    for (const auto& entry : std::filesystem::directory_iterator(abs.parent_path(), ec)) {
      const auto pid = pid_after(entry.path().filename().string(), prefix);
      if (pid && !process_alive(*pid) && return_carried(entry.path(), abs) &&
          std::filesystem::remove_all(entry.path(), ec) > 0)
        ++removed;
    }
  }
  return removed;
}

ManifestText split_manifest(std::string text) {
  ManifestText m;
  std::size_t at = std::string::npos;
  for (std::size_t from = 0;;) {  // the last line that is `outputs:` or `outputs: {}`
    const auto found = text.find("outputs:", from);
    if (found == std::string::npos) break;
    const auto eol = text.find('\n', found);
    const std::string_view rest(text.data() + found + 8, (eol == std::string::npos ? text.size() : eol) - found - 8);
    if ((found == 0 || text[found - 1] == '\n') && (rest.empty() || rest == " {}")) at = found;
    from = found + 8;
  }
  if (at == std::string::npos) {
    m.head = std::move(text);
    return m;
  }
  m.has_outputs = true;
  m.outputs_line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
  const auto eol = text.find('\n', at);
  for (std::size_t bol = eol == std::string::npos ? text.size() : eol + 1; bol < text.size();) {
    const auto end = text.find('\n', bol);
    m.outputs.push_back(text.substr(bol, (end == std::string::npos ? text.size() : end) - bol));
    bol = end == std::string::npos ? text.size() : end + 1;
  }
  // An empty map, as yaml-cpp writes it below its key.
  if (m.outputs.size() == 1 && m.outputs.front() == "  {}") m.outputs.clear();
  text.resize(at);
  m.head = std::move(text);
  return m;
}

std::vector<std::pair<std::string, std::string>> manifest_outputs(const ManifestText& m,
                                                                  const std::filesystem::path& file) {
  std::vector<std::pair<std::string, std::string>> out;
  out.reserve(m.outputs.size());
  for (std::size_t i = 0; i < m.outputs.size(); ++i) {
    const std::string& line = m.outputs[i];
    const int number = m.outputs_line + 1 + static_cast<int>(i);
    const auto bad = [&] {
      return usage_error("{}:{}: outputs: expected '  NAME: SHA256' (a file name, then its SHA-256 digest), got '{}'",
                         file.string(), number, line);
    };
    if (line.size() < 2 || line.compare(0, 2, "  ") != 0 || line.size() < 2 + 66) throw bad();
    const std::string digest = line.substr(line.size() - 64);
    const std::string key = line.substr(2, line.size() - 2 - 66);
    if (line.compare(line.size() - 66, 2, ": ") != 0 || key.empty()) throw bad();
    if (key.front() == '"' || key.front() == '\'') {
      // Quoted as yaml-cpp quotes a key that needs it: read as YAML.
      try {
        const YAML::Node k = YAML::Load(key);
        if (!k.IsScalar()) throw bad();
        out.emplace_back(k.Scalar(), digest);
      } catch (const YAML::Exception&) {
        throw bad();
      }
    } else {
      if (key.find(": ") != std::string::npos || key.find(" #") != std::string::npos) throw bad();
      out.emplace_back(key, digest);
    }
  }
  return out;
}

bool is_uampc_manifest(const std::filesystem::path& file) {
  // The head only: `outputs`, the last key, may list every per-step file.
  std::string content;
  {
    std::ifstream in(file, std::ios::binary);
    if (!in) return false;
    std::ostringstream s;
    s << in.rdbuf();
    content = s.str();
  }
  YAML::Node loaded;
  try {
    loaded = YAML::Load(split_manifest(std::move(content)).head);
  } catch (const YAML::Exception&) {
    return false;
  }
  const YAML::Node& m = loaded;
  if (!m.IsMap()) return false;
  const auto text = [](const YAML::Node& n) { return n && n.IsScalar() ? n.Scalar() : std::string(); };
  if (m["format"]) {
    const std::string f = text(m["format"]);
    const std::string_view prefix = "uampc-output ";
    return f.size() > prefix.size() && f.compare(0, prefix.size(), prefix) == 0 &&
           f.find_first_not_of("0123456789", prefix.size()) == std::string::npos;
  }
  // Written before the marker: what every manifest of run and merge has held.
  const YAML::Node& uampc = m["uampc"];
  const std::string command = text(m["command"]);
  return uampc && uampc.IsMap() && !text(uampc["version"]).empty() && uampc["git_revision"] &&
         uampc["git_revision"].IsScalar() && (command == "run" || command == "merge") && m["resolved_config"] &&
         m["resolved_config"].IsScalar();
}

std::vector<std::string> foreign_entries(const std::filesystem::path& dir) {
  using std::filesystem::file_type;
  std::vector<std::string> foreign;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return foreign;
  const auto output_file = [](std::string_view name) {
    return std::find(std::begin(kOutputFiles), std::end(kOutputFiles), name) != std::end(kOutputFiles);
  };
  const bool manifest = std::filesystem::symlink_status(dir / "manifest.yaml", ec).type() == file_type::regular &&
                        is_uampc_manifest(dir / "manifest.yaml");
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    const file_type type = type_of(entry);
    if (type == file_type::regular && (output_file(name) || is_figure_name(name))) {
      if (manifest) continue;
      foreign.push_back(name == "manifest.yaml" ? "manifest.yaml (not a manifest uampc wrote)"
                                                : fmt::format("{} (beside no uampc manifest.yaml)", name));
    } else if (type == file_type::regular && (output_file(temp_of(name)) || temp_of(name) == "probe")) {
      continue;
    } else if (type == file_type::directory && (name == "shards" || name == "logs")) {
      continue;
    } else if (type == file_type::directory && name == "steps") {
      std::error_code steps_ec;
      for (const auto& step : std::filesystem::directory_iterator(entry.path(), steps_ec)) {
        const std::string file = step.path().filename().string();
        if (type_of(step) != file_type::regular || !(is_steps_file_name(file) || is_steps_file_name(temp_of(file))))
          foreign.push_back("steps/" + file);
      }
      if (steps_ec) foreign.push_back(fmt::format("steps/ (cannot be listed: {})", steps_ec.message()));
    } else {
      foreign.push_back(name);
    }
  }
  if (ec) foreign.push_back(fmt::format("(cannot be listed: {})", ec.message()));
  std::sort(foreign.begin(), foreign.end());
  return foreign;
}

std::vector<std::string> command_line() {
  std::vector<std::string> args;
  std::ifstream f("/proc/self/cmdline", std::ios::binary);
  std::string arg;
  while (std::getline(f, arg, '\0')) args.push_back(arg);
  return args;
}

OutputDirectory::OutputDirectory(std::filesystem::path target, Mode mode) : target_(std::move(target)), mode_(mode) {
  place_ = absolute_dir(target_);
  std::error_code ec;
  // A link is followed (out/ linked to a larger disk): the unit is the directory it names,
  // and the link stays.
  if (std::filesystem::is_symlink(place_, ec)) {
    auto real = std::filesystem::canonical(place_, ec);
    if (ec)
      throw usage_error("output directory {} is a symbolic link to {}, which does not exist; create that directory "
                        "or choose another --out",
                        target_.string(), std::filesystem::read_symlink(place_, ec).string());
    place_ = std::move(real);
  }
  parent_ = place_.parent_path();
  const std::string name = place_.filename().string();
  std::filesystem::create_directories(parent_, ec);
  if (ec || !std::filesystem::is_directory(parent_))
    throw usage_error("output directory {}: cannot create {}: {}", target_.string(), parent_.string(),
                      ec ? ec.message() : std::string("a file of that name exists"));
  if (std::filesystem::exists(place_, ec) && !std::filesystem::is_directory(place_, ec))
    throw usage_error("output directory {}: cannot create it: a file of that name exists", target_.string());

  // What uampc did not write is refused before anything is created beside it.
  refuse_foreign(Error::Kind::usage, mode == Mode::replace ? "refusing to replace it" : "refusing to write into it");

  // The lock: a file beside the directory, so that it outlives the swap of the directory.
  // A lock taken on a file another run has just removed is taken again on the new file.
  lock_ = parent_ / fmt::format(".{}.lock", name);
  for (int attempt = 0;; ++attempt) {
    lock_fd_ = ::open(lock_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (lock_fd_ < 0)
      throw usage_error("output directory {}: cannot write in {} ({})", target_.string(), parent_.string(),
                        std::strerror(errno));
    if (::flock(lock_fd_, (mode == Mode::replace ? LOCK_EX : LOCK_SH) | LOCK_NB) != 0) {
      const int err = errno;
      ::close(lock_fd_);
      lock_fd_ = -1;
      if (err == EWOULDBLOCK)
        throw run_error("output directory {} is in use by another uampc run (lock {}); wait for it to finish "
                        "or choose another --out",
                        target_.string(), lock_.string());
      throw run_error("output directory {}: cannot lock {}: {}", target_.string(), lock_.string(),
                      std::strerror(err));
    }
    struct stat held {}, named {};
    if (::fstat(lock_fd_, &held) == 0 && ::stat(lock_.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev)
      break;
    ::close(lock_fd_);
    lock_fd_ = -1;
    if (attempt > 100) throw run_error("output directory {}: cannot lock {}", target_.string(), lock_.string());
  }

  try {
    remove_stale_temporaries(place_);
    if (mode == Mode::shared) {
      check_writable_directory(target_);
      return;
    }
    // Created here, by this process, or not at all: mkdir fails on a name that exists (one a
    // dead process with this PID left), and then the next name is tried.
    for (int attempt = 0;; ++attempt) {
      staging_ = unused_staging_name(place_);
      if (::mkdir(staging_.c_str(), 0777) == 0) break;
      const int err = errno;
      if (err != EEXIST || attempt > 1000) {
        staging_.clear();
        throw usage_error("output directory {}: cannot write in {}: {}", target_.string(), parent_.string(),
                          std::strerror(err));
      }
    }
  } catch (...) {
    release_lock();
    throw;
  }
}

std::filesystem::path OutputDirectory::beside(std::string_view what) const {
  return parent_ / fmt::format(".{}.{}", place_.filename().string(), what);
}

void OutputDirectory::refuse_foreign(Error::Kind kind, std::string_view refusal) const {
  const auto foreign = foreign_entries(place_);
  if (foreign.empty()) return;
  const std::size_t shown = std::min<std::size_t>(foreign.size(), 3);
  throw Error(kind, fmt::format("output directory {} exists and is not a uampc output: it holds what uampc did not "
                                "write ({}{}); {}, nothing was changed: choose another --out, or move {} elsewhere",
                                target_.string(), fmt::join(foreign.begin(), foreign.begin() + shown, ", "),
                                foreign.size() > shown ? fmt::format(" and {} more", foreign.size() - shown) : "",
                                refusal, foreign.size() == 1 ? "it" : "them"));
}

void OutputDirectory::release_lock() {
  if (lock_fd_ < 0) return;
  // The lock file stays: removing it would need a moment of exclusive hold, in which a
  // shard starting beside the others (a shared hold) would be refused as if a run held it.
  ::close(lock_fd_);
  lock_fd_ = -1;
}

OutputDirectory::~OutputDirectory() {
  std::error_code ec;
  if (mode_ == Mode::replace && !published_ && !keep_staging_ && !staging_.empty())
    std::filesystem::remove_all(staging_, ec);
  release_lock();
}

namespace {

// The regular files under `root`, as `prefix` + their '/'-separated path below it.
void list_files(const std::filesystem::path& root, const std::string& prefix,
                std::vector<std::pair<std::string, std::filesystem::path>>& out) {
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(root, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec))
    if (it->symlink_status(ec).type() == std::filesystem::file_type::regular)
      out.emplace_back(prefix + it->path().lexically_relative(root).generic_string(), it->path());
  if (ec) throw run_error("cannot list the files of {}: {}", root.string(), ec.message());
}

}  // namespace

std::vector<std::pair<std::string, std::filesystem::path>> OutputDirectory::files_to_publish() const {
  std::vector<std::pair<std::string, std::filesystem::path>> out;
  std::error_code ec;
  const auto kept_apart = [](const std::string& name) { return name == "shards" || name == "logs"; };
  for (const auto& entry : std::filesystem::directory_iterator(dir(), ec)) {
    const std::string name = entry.path().filename().string();
    if (kept_apart(name)) continue;
    const auto type = entry.symlink_status(ec).type();
    if (type == std::filesystem::file_type::regular) out.emplace_back(name, entry.path());
    else if (type == std::filesystem::file_type::directory) list_files(entry.path(), name + "/", out);
  }
  if (ec) throw run_error("cannot list the files of {}: {}", dir().string(), ec.message());
  if (mode_ == Mode::replace) {
    // As publish() moves them in: what is brought first, then what is carried, each only
    // where the new outputs hold no directory of that name.
    std::vector<std::string> taken;
    const auto add = [&](const std::filesystem::path& from, const std::string& name) {
      std::error_code e;
      if (kept_apart(name) || !std::filesystem::is_directory(from, e) || std::filesystem::exists(staging_ / name, e) ||
          std::find(taken.begin(), taken.end(), name) != taken.end())
        return;
      taken.push_back(name);
      list_files(from, name + "/", out);
    };
    for (const auto& [from, name] : brought_) add(from, name);
    if (std::filesystem::exists(place_, ec))
      for (const auto& keep : carried_) add(place_ / keep, keep);
  }
  std::sort(out.begin(), out.end());
  return out;
}

void OutputDirectory::publish() {
  if (mode_ == Mode::shared || published_) return;
  std::error_code ec;
  const bool replacing = std::filesystem::exists(place_, ec);
  // Checked again: files may have been added while the run computed.
  if (replacing) refuse_foreign(Error::Kind::run, "the new outputs were not published");
  // What joins the new outputs: the directories brought from elsewhere (a run's per-step
  // files, kept beside the target with its pieces) and, from the target, the shard results
  // other runs wrote there (`uampc merge` reads them), the job logs the scheduler scripts
  // write there (scripts/slurm) and whatever else carry() named. Every move is undone when
  // a later one, or the publishing itself, fails: none of them is ever removed with the
  // staging directory.
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> moved;  // from, to
  const auto move_in = [&](const std::filesystem::path& from, const std::string& name) {
    std::error_code move_ec;
    if (!std::filesystem::is_directory(from, move_ec) || std::filesystem::exists(staging_ / name, move_ec)) return;
    std::filesystem::rename(from, staging_ / name, move_ec);
    if (move_ec)
      throw run_error("cannot move {} into the new output: {} (the new outputs were not published; {} is as it was)",
                      from.string(), move_ec.message(), target_.string());
    moved.emplace_back(from, staging_ / name);
  };
  try {
    for (const auto& [from, name] : brought_) move_in(from, name);
    if (replacing) {
      for (const auto& keep : carried_) move_in(place_ / keep, keep);
      exchange_directories(staging_, place_, target_);
    } else {
      std::filesystem::rename(staging_, place_, ec);
      if (ec) throw run_error("cannot rename {} to {}: {}", staging_.string(), target_.string(), ec.message());
    }
  } catch (const Error& err) {
    std::string lost;
    for (auto m = moved.rbegin(); m != moved.rend(); ++m) {
      std::error_code back;
      std::filesystem::rename(m->second, m->first, back);
      if (back) lost += fmt::format("; {} could not be moved back ({})", m->first.string(), back.message());
    }
    if (lost.empty()) throw;
    // What could not be put back stays, under a name no run removes.
    const auto kept = beside(fmt::format("kept.{}.{}", ::getpid(), g_staging_counter++));
    std::error_code keep_ec;
    std::filesystem::rename(staging_, kept, keep_ec);
    if (keep_ec) keep_staging_ = true;
    throw Error(err.kind(),
                fmt::format("{}{}: it is kept in {}", err.what(), lost, (keep_ec ? staging_ : kept).string()));
  }
  published_ = true;
  if (replacing) std::filesystem::remove_all(staging_, ec);  // now the old contents
}

void exchange_directories(const std::filesystem::path& fresh, const std::filesystem::path& target,
                          const std::filesystem::path& shown) {
  if (::renameat2(AT_FDCWD, fresh.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) return;
  const int err = errno;
  if (err == EINVAL || err == ENOSYS || err == EOPNOTSUPP) return replace_by_renames(fresh, target, shown);
  throw run_error("cannot replace {} with the new output: {}", shown.string(), std::strerror(err));
}

void replace_by_renames(const std::filesystem::path& fresh, const std::filesystem::path& target,
                        const std::filesystem::path& shown) {
  // Named like a staging directory, so that if this process dies between the renames the
  // next run removes it (remove_stale_temporaries).
  const auto aside = unused_staging_name(target);
  std::error_code ec;
  std::filesystem::rename(target, aside, ec);
  if (ec) throw run_error("cannot replace {} with the new output: {}", shown.string(), ec.message());
  std::filesystem::rename(fresh, target, ec);
  if (ec) {
    std::error_code back;
    std::filesystem::rename(aside, target, back);
    throw run_error("cannot replace {} with the new output: {}", shown.string(), ec.message());
  }
  std::filesystem::remove_all(aside, ec);  // the old contents; a leftover is removed by the next run
}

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
