#include "config/identity.hpp"

#include <fstream>
#include <sstream>
#include <type_traits>
#include <variant>

#include "config/sections/sections.hpp"
#include "uampc/version.hpp"

namespace uampc::config {

namespace {
// Separators inside a key's digest: before each value (one per grid point) and after each
// piece of it, so that ["ab"] and ["a", "b"] differ.
constexpr std::string_view kValue = "\x1e", kPiece = "\x1f";
}  // namespace

Identity& Identity::at(std::string_view key) {
  auto it = index_.find(key);
  if (it == index_.end()) {
    it = index_.emplace(std::string(key), entries_.size()).first;
    entries_.push_back(Entry{std::string(key)});
  }
  current_ = it->second;
  Entry& e = entries_[current_];
  e.digest = fingerprint(kValue, e.digest);
  return *this;
}

Identity& Identity::text(std::string_view v) {
  Entry& e = entries_.at(current_);
  e.digest = fingerprint(kPiece, fingerprint(v, e.digest));
  ++e.pieces;
  return *this;
}

Identity& Identity::file(const std::filesystem::path& p) {
  auto it = files_.find(p.string());
  if (it == files_.end()) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    it = files_.emplace(p.string(), fingerprint(s.str())).first;
  }
  return text(fmt::format("{:016x}", it->second));
}

Identity& Identity::param(const ParamValue& v) {
  std::visit(
      [&](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, double>) real(x);
        else if constexpr (std::is_same_v<T, long long>) integer(x);
        else if constexpr (std::is_same_v<T, bool>) text(x ? "true" : "false");
        else if constexpr (std::is_same_v<T, std::string>) text(x);
        else {
          static_assert(std::is_same_v<T, BeliefSpec>, "a new ParamValue alternative needs its identity text");
          // Every field, whatever the source: a field the source does not use only ever
          // holds its default.
          integer(static_cast<int>(x.source)).matrix(x.given.mu).matrix(x.given.sigma);
          const OnlineBeliefSpec& o = x.online;
          integer(static_cast<int>(o.prior)).matrix(o.given.mu).matrix(o.given.sigma).real(o.strength).real(o.forgetting);
        }
      },
      v);
  return *this;
}

std::size_t Identity::pieces(std::string_view key) const {
  const auto it = index_.find(key);
  return it == index_.end() ? 0 : entries_[it->second].pieces;
}

ExperimentIdentity Identity::finish() const {
  ExperimentIdentity out;
  std::uint64_t h = kFingerprintStart;
  for (const auto& e : entries_) {
    out.keys.emplace_back(e.key, e.digest);
    h = fingerprint(fmt::format("{} {:016x}\n", e.key, e.digest), h);
  }
  out.fingerprint = h;
  return out;
}

ExperimentIdentity experiment_identity(const Experiment& e) {
  Identity id;
  id.at("uampc").text(kVersion);  // another version may compute other numbers
  identify_sections(id, e);
  return id.finish();
}

}  // namespace uampc::config
