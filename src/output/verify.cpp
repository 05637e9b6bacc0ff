#include "output/verify.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <system_error>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "error.hpp"
#include "output/output.hpp"
#include "output/provenance.hpp"
#include "sha256.hpp"

namespace uampc {

namespace {

// A name `outputs` may hold: a relative path below the directory, '/'-separated, with no
// empty, `.` or `..` component (a manifest naming /etc/passwd or ../x is not uampc's).
bool is_inside_name(const std::string& name) {
  if (name.empty() || name.front() == '/' || name.back() == '/') return false;
  std::size_t start = 0;
  for (;;) {
    const auto slash = name.find('/', start);
    const std::string part = name.substr(start, slash - start);
    if (part.empty() || part == "." || part == "..") return false;
    if (slash == std::string::npos) return true;
    start = slash + 1;
  }
}

// Every entry of `dir` but the manifest, as verify looks at it: regular files (at the top
// and below), and what is not one (a link, a device), which counts as extra.
void list_entries(const std::filesystem::path& dir, std::map<std::string, std::filesystem::path>& files,
                  Verification& v) {
  using std::filesystem::file_type;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    const file_type type = entry.symlink_status(ec).type();
    if (name == "manifest.yaml" && type == file_type::regular) continue;
    if ((name == "shards" || name == "logs") && type == file_type::directory) {
      v.not_covered.push_back(name + "/");
      continue;
    }
    if (type == file_type::regular && is_figure_name(name)) {
      v.not_covered.push_back(name);
      continue;
    }
    if (type == file_type::regular) {
      files.emplace(name, entry.path());
    } else if (type == file_type::directory) {
      std::error_code sub_ec;
      for (auto it = std::filesystem::recursive_directory_iterator(entry.path(), sub_ec);
           !sub_ec && it != std::filesystem::recursive_directory_iterator(); it.increment(sub_ec)) {
        const auto t = it->symlink_status(sub_ec).type();
        if (t == file_type::directory) continue;
        const std::string rel = name + "/" + it->path().lexically_relative(entry.path()).generic_string();
        if (t == file_type::regular) files.emplace(rel, it->path());
        else v.extra.push_back(rel + " (not a regular file)");
      }
      if (sub_ec) throw run_error("cannot list {}: {}", entry.path().string(), sub_ec.message());
    } else {
      v.extra.push_back(name + " (not a regular file)");
    }
  }
  if (ec) throw run_error("cannot list {}: {}", dir.string(), ec.message());
}

}  // namespace

Verification verify_outputs(const std::filesystem::path& dir, int threads) {
  std::error_code ec;
  const auto manifest = dir / "manifest.yaml";
  if (!std::filesystem::is_directory(dir, ec))
    throw usage_error("verify: {} is not a directory (give the output directory of a run)", dir.string());
  if (std::filesystem::symlink_status(manifest, ec).type() != std::filesystem::file_type::regular ||
      !is_uampc_manifest(manifest))
    throw usage_error("verify: {} is not a uampc output directory: it holds no manifest.yaml that uampc wrote",
                      dir.string());
  std::string text;
  {
    std::ifstream in(manifest, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    if (!in) throw run_error("verify: cannot read {}", manifest.string());
    text = s.str();
  }
  const ManifestText split = split_manifest(std::move(text));
  YAML::Node root;
  try {
    root = YAML::Load(split.head);
  } catch (const YAML::Exception& ex) {
    throw usage_error("verify: {}: not valid YAML: {}", manifest.string(), ex.what());
  }
  if (!split.has_outputs) {
    const std::string format = root["format"] && root["format"].IsScalar() ? root["format"].Scalar() : "";
    throw usage_error("verify: {} records no digests of the outputs (no `outputs` key): {}; nothing to verify "
                      "(run the experiment again with this uampc to have them)",
                      manifest.string(),
                      format == kManifestFormat
                          ? std::string("it lacks a key every manifest of this format holds")
                          : fmt::format("it was written by an older uampc ({}), before manifests held them",
                                        format.empty() ? "no format key" : "format " + format));
  }
  std::map<std::string, std::string> want;
  int line = split.outputs_line;
  for (const auto& [name, digest] : manifest_outputs(split, manifest)) {
    ++line;
    if (!is_inside_name(name) || name == "manifest.yaml")
      throw usage_error("verify: {}:{}: outputs: '{}' is not the name of a file under the output directory",
                        manifest.string(), line, name);
    if (!is_sha256_hex(digest))
      throw usage_error("verify: {}:{}: outputs.{} must be a SHA-256 digest (64 lowercase hexadecimal digits), "
                        "got '{}'",
                        manifest.string(), line, name, digest);
    if (!want.emplace(name, digest).second)
      throw usage_error("verify: {}:{}: outputs: '{}' is listed twice", manifest.string(), line, name);
  }

  Verification v;
  v.listed = want.size();
  v.manifest_sha256 = sha256_file(manifest);
  std::map<std::string, std::filesystem::path> present;
  list_entries(dir, present, v);
  std::vector<std::pair<std::string, std::filesystem::path>> to_hash;
  for (const auto& [name, path] : present) {
    if (want.count(name)) to_hash.emplace_back(name, path);
    else v.extra.push_back(name);
  }
  for (const auto& [name, digest] : want)
    if (!present.count(name)) v.missing.push_back(name);
  for (const FileDigest& d : digest_files(std::move(to_hash), threads))
    if (d.sha256 != want.at(d.name)) v.changed.push_back(d.name);
  for (auto* list : {&v.changed, &v.missing, &v.extra, &v.not_covered}) std::sort(list->begin(), list->end());
  return v;
}

std::string format_verification(const std::filesystem::path& dir, const Verification& v) {
  std::string out;
  for (const auto& n : v.changed) out += fmt::format("changed: {}\n", n);
  for (const auto& n : v.missing) out += fmt::format("missing: {}\n", n);
  for (const auto& n : v.extra) out += fmt::format("extra: {}\n", n);
  const std::string uncovered =
      v.not_covered.empty() ? std::string() : fmt::format("; not covered by digests: {}", fmt::join(v.not_covered, ", "));
  if (v.ok())
    out += fmt::format("{}: all {} files match the digests of its manifest.yaml (the manifest itself: sha256 {}){}\n",
                       dir.string(), v.listed, v.manifest_sha256, uncovered);
  else
    out += fmt::format("{}: {} changed, {} missing, {} extra, of the {} files its manifest.yaml lists{}\n",
                       dir.string(), v.changed.size(), v.missing.size(), v.extra.size(), v.listed, uncovered);
  return out;
}

}  // namespace uampc
