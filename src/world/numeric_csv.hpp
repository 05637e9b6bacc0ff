// Strict reading of the small numeric CSV files uampc exchanges (trajectories, human
// replays): a fixed header, then one row per step numbered t = 0, 1, 2, ...
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace uampc {

// The data columns after `t`, row by row. `what` names the kind of file in messages
// ("trajectory", "human replay"). Throws a usage Error "FILE:LINE: ..." on a missing
// file, a header other than `header`, a row with the wrong number of fields, a field
// that is not a finite number, a t that is not the row index, or no rows at all.
std::vector<std::vector<double>> read_numeric_csv(const std::filesystem::path& file,
                                                  const std::string& header,
                                                  const std::string& what);

}  // namespace uampc
