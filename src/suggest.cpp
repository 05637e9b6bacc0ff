#include "suggest.hpp"

#include <algorithm>
#include <cctype>

#include <fmt/format.h>

namespace uampc {

namespace {

char lower(char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); }

}  // namespace

int edit_distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1, 0));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = static_cast<int>(i);
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const int cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

std::optional<std::string> nearest(std::string_view word, const std::vector<std::string>& candidates,
                                   int max_edits) {
  const std::string* best = nullptr;
  int best_d = 0;
  for (const auto& c : candidates) {
    const int d = edit_distance(word, c);
    if (!best || d < best_d) {
      best = &c;
      best_d = d;
    }
  }
  if (!best || best_d > max_edits || best_d >= static_cast<int>(word.size())) return std::nullopt;
  return *best;
}

std::optional<std::string> nearest(std::string_view word, const std::vector<std::string>& candidates) {
  // A typo changes a few characters; beyond that a suggestion misleads more than it helps.
  return nearest(word, candidates, std::max(1, static_cast<int>(word.size()) / 3));
}

std::string did_you_mean(std::string_view suggestion) {
  return fmt::format("; did you mean '{}'?", suggestion);
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  const auto n = nearest(word, candidates);
  return n ? did_you_mean(*n) : std::string();
}

}  // namespace uampc
