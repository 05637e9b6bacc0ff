#include "experiment/fingerprint.hpp"

#include <algorithm>

namespace uampc {

std::uint64_t fingerprint(std::string_view text, std::uint64_t h) {
  for (unsigned char ch : text) h = (h ^ ch) * 0x100000001b3ULL;
  return h;
}

std::vector<std::string> ExperimentIdentity::differences(const ExperimentIdentity& other) const {
  std::vector<std::string> out;
  const auto digest = [](const ExperimentIdentity& id, const std::string& key) -> const std::uint64_t* {
    for (const auto& [k, d] : id.keys)
      if (k == key) return &d;
    return nullptr;
  };
  for (const auto& [k, d] : keys) {
    const std::uint64_t* o = digest(other, k);
    if (!o || *o != d) out.push_back(k);
  }
  for (const auto& [k, d] : other.keys)
    if (!digest(*this, k)) out.push_back(k);
  return out;
}

}  // namespace uampc
