#include "config/identity.hpp"

#include <algorithm>
#include <array>
#include <fstream>
#include <sstream>
#include <type_traits>
#include <variant>

#include "config/sections/sections.hpp"
#include "sha256.hpp"
#include "uampc/version.hpp"

namespace uampc::config {

namespace {
// Separators inside a key's digest: before each value (one per grid point) and after each
// piece of it, so that ["ab"] and ["a", "b"] differ.
constexpr std::string_view kValue = "\x1e", kPiece = "\x1f";
}  // namespace

// Axes longer than this are not tracked (a key that varies along one alone then has the
// digest of its values at every point): the memory stays bounded whatever the grid.
constexpr std::size_t kTrackedAxis = std::size_t{1} << 16;

void Identity::close(Entry& e) const {
  if (!e.open) return;
  if (e.values == 0) {
    e.first = e.value;
    e.tracks.resize(lengths_.size());
    for (std::size_t a = 0; a < lengths_.size(); ++a) {
      if (lengths_[a] > kTrackedAxis) {
        e.tracks[a].function = false;
        continue;
      }
      e.tracks[a].value.resize(lengths_[a]);
      e.tracks[a].seen.resize(lengths_[a]);
    }
  } else if (e.value != e.first) {
    e.same = false;
  }
  for (std::size_t a = 0; a < e.tracks.size() && a < digits_.size(); ++a) {
    AxisTrack& t = e.tracks[a];
    if (!t.function) continue;
    const std::size_t d = digits_[a];
    if (!t.seen[d]) t.seen[d] = 1, t.value[d] = e.value;
    else if (t.value[d] != e.value) t.function = false;
  }
  e.sequence = fingerprint(fmt::format("{}{:016x}", kValue, e.value), e.sequence);
  ++e.values;
  e.open = false;
}

void Identity::next_point(std::vector<std::size_t> digits) {
  for (auto& e : entries_) close(e);
  digits_ = std::move(digits);
  ++point_;
}

Identity& Identity::at(std::string_view key) {
  auto it = index_.find(key);
  if (it == index_.end()) {
    it = index_.emplace(std::string(key), entries_.size()).first;
    entries_.emplace_back().key = std::string(key);
  }
  current_ = it->second;
  Entry& e = entries_[current_];
  close(e);
  e.value = kFingerprintStart;
  e.open = true;
  e.point = point_;
  return *this;
}

Identity& Identity::text(std::string_view v) {
  Entry& e = entries_.at(current_);
  e.value = fingerprint(kPiece, fingerprint(v, e.value));
  ++e.pieces;
  return *this;
}

Identity& Identity::file(const std::filesystem::path& p) {
  auto it = files_.find(p.string());
  if (it == files_.end()) {
    // In blocks, for both digests at once: a large file is never held whole.
    std::ifstream in(p, std::ios::binary);
    const bool opened = in.is_open();
    std::uint64_t h = kFingerprintStart;
    Sha256 sha;
    std::array<char, 1 << 16> block;
    while (in) {
      in.read(block.data(), static_cast<std::streamsize>(block.size()));
      const std::string_view got(block.data(), static_cast<std::size_t>(in.gcount()));
      h = fingerprint(got, h);
      sha.update(got);
    }
    it = files_.emplace(p.string(), h).first;
    // A file that cannot be read has no digest to record (its reader refuses it before this).
    if (opened && !in.bad())
      inputs_.push_back(InputFile{entries_.at(current_).key, p, sha.hex()});
  }
  return text(fmt::format("{:016x}", it->second));
}

Identity& Identity::mujoco_model(const std::filesystem::path& p) {
  auto it = models_.find(p.string());
  if (it == models_.end()) it = models_.emplace(p.string(), mujoco_model_files(p)).first;
  const std::string key = entries_.at(current_).key;
  file(p).integer(static_cast<long long>(it->second.size()));
  for (const auto& f : it->second) text(f.name);
  for (const auto& f : it->second) {
    // A key is one line of a shard: a control character in a file's name is shown as '?'.
    std::string name = f.name;
    for (char& c : name)
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
    at(fmt::format("{}[{}]", key, name)).file(f.path);
  }
  return *this;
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

std::optional<std::uint64_t> Identity::value(std::string_view key) const {
  const auto it = index_.find(key);
  if (it == index_.end() || entries_[it->second].point != point_) return std::nullopt;
  return entries_[it->second].value;
}

std::uint64_t Identity::digest(Entry e) const {
  close(e);
  // One value at every point: its digest alone.
  if (e.same) return fingerprint(fmt::format("={:016x}", e.first));
  // A function of one axis (the first such): its values along the axis.
  for (std::size_t a = 0; a < e.tracks.size(); ++a) {
    const AxisTrack& t = e.tracks[a];
    if (!t.function || std::find(t.seen.begin(), t.seen.end(), 0) != t.seen.end()) continue;
    std::uint64_t h = fingerprint(fmt::format("axis {}", a));
    for (const std::uint64_t v : t.value) h = fingerprint(fmt::format("{}{:016x}", kValue, v), h);
    return h;
  }
  // Else every value in grid order.
  return fingerprint(fmt::format("*{:016x}", e.sequence));
}

ExperimentIdentity Identity::finish() const {
  ExperimentIdentity out;
  std::uint64_t h = kFingerprintStart;
  for (const Entry& e : entries_) {
    const std::uint64_t d = digest(e);
    out.keys.emplace_back(e.key, d);
    h = fingerprint(fmt::format("{} {:016x}\n", e.key, d), h);
  }
  out.fingerprint = h;
  return out;
}

ExperimentIdentity experiment_identity(const Experiment& e, std::vector<std::vector<std::string>>* canonical,
                                       std::vector<InputFile>* inputs) {
  Identity id;
  id.at("uampc").text(kVersion);  // another version may compute other numbers
  if (canonical) canonical->clear();
  identify_sections(id, e, [&](const GridPoint& gp) {
    if (!canonical) return;
    auto& values = canonical->emplace_back();
    for (const auto& c : gp.coordinates) {
      // The axis's own key, the keys under it (a map swept whole) and the key it lies under
      // (an entry of robot.locked): their values at this point, as the identity writes them.
      std::uint64_t h = kFingerprintStart;
      for (std::size_t i = 0; i < id.size(); ++i) {
        const std::string& k = id.key(i);
        if (k != c.key && !is_under(k, c.key) && !is_under(c.key, k)) continue;
        if (const auto v = id.value(k)) h = fingerprint(fmt::format("{} {:016x}\n", k, *v), h);
      }
      values.push_back(fmt::format("{:016x}", h));
    }
  });
  if (inputs)
    for (const InputFile& f : id.inputs())
      if (std::none_of(inputs->begin(), inputs->end(), [&](const InputFile& g) { return g.path == f.path; }))
        inputs->push_back(f);
  return id.finish();
}

}  // namespace uampc::config
