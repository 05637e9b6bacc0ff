// Where the data shipped with uampc (fetch.urdf, trajectories/, configs/) is found at run
// time, so that a build tree, a copied build and an installed prefix all work without a
// path compiled in.
#pragma once

#include <filesystem>
#include <string_view>

namespace uampc {

// The data directory, the first of these that holds fetch.urdf:
//   $UAMPC_DATA_DIR, when set and not empty (then the only place searched);
//   <directory of the running executable>/share/uampc   (a build tree);
//   <directory of the running executable>/../share/uampc (an installed prefix).
// Throws a usage Error listing the places searched when none does.
std::filesystem::path data_dir();

// data_dir() / name, e.g. data_file("fetch.urdf").
std::filesystem::path data_file(std::string_view name);

}  // namespace uampc
