// What a run's manifest says of where and how its outputs came to be: the machine, the
// build and its libraries, the time in UTC, and the SHA-256 of every file it wrote.
#pragma once

#include <chrono>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace uampc {

// A moment as ISO 8601 in UTC to the millisecond: 2026-12-25T12:34:56.789Z.
std::string utc_time(std::chrono::system_clock::time_point t);
inline std::string utc_now() { return utc_time(std::chrono::system_clock::now()); }

// This machine: its host name, and its system as uname(2) gives it ("Linux 6.1.0-18-amd64
// #1 SMP ... x86_64").
std::string host_name();
std::string os_description();

// This build: the compiler and its version, CMake's build type, and per library it is
// built with (Eigen, yaml-cpp, fmt, MuJoCo, urdfdom, TinyXML, OpenSSL) the version, from its
// headers or, where they have none, from CMake's package; for MuJoCo and OpenSSL the library
// loaded at run time, then the headers built against.
struct BuildDescription {
  std::string compiler;
  std::string build_type;
  std::vector<std::pair<std::string, std::string>> libraries;  // name, version
};
const BuildDescription& build_description();

// Where and when a process ran: what a shard result carries for the merged manifest.
struct RunPlace {
  std::string host, os;         // host_name(), os_description()
  std::string started, finished;  // utc_time
};

// One output file by its name under the output directory ('/'-separated: table.csv,
// steps/point000_trial00000_bhu.csv) and the SHA-256 of its bytes.
struct FileDigest {
  std::string name;
  std::string sha256;
};
// The digests of `files` (name, where the file is now), sorted by name, read on up to
// `threads` threads (0: all cores). Throws a run Error naming a file that cannot be read.
std::vector<FileDigest> digest_files(std::vector<std::pair<std::string, std::filesystem::path>> files, int threads);

}  // namespace uampc
