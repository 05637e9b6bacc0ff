// "Did you mean ...?": the closest known name to a misspelt one.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace uampc {

// Optimal string alignment distance (insertions, deletions, substitutions and swaps of
// two adjacent characters), case-insensitive, so "q" is close to "Q".
int edit_distance(std::string_view a, std::string_view b);

// The candidate closest to `word` (the first of equals) when it is a plausible typo: at
// most max(1, |word| / 3) edits away, and sharing at least one character with the word
// ("D" is not a typo of "A").
std::optional<std::string> nearest(std::string_view word, const std::vector<std::string>& candidates);
// The same with an explicit bound on the edits (long compound names, where a missing
// word is a plausible slip).
std::optional<std::string> nearest(std::string_view word, const std::vector<std::string>& candidates,
                                   int max_edits);

// "; did you mean 'x'?", to end a message.
std::string did_you_mean(std::string_view suggestion);
// That for the nearest candidate, or "" when none is close.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

}  // namespace uampc
