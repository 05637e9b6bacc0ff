// Where the data shipped with uampc (fetch.urdf, trajectories/, configs/) is found at run
// time, so that a build tree, a copied build and an installed prefix all work without a
// path compiled in.
#pragma once

#include <filesystem>
#include <string_view>
#include <vector>

namespace uampc {

// The data directory, the first of these that holds fetch.urdf:
//   $UAMPC_DATA_DIR, when set and not empty (then the only place searched);
//   the places set_data_dir_candidates named, when a program other than the uampc
//   executable (the Python module, whose executable is the interpreter) named some;
//   <directory of the running executable>/share/uampc   (a build tree);
//   <directory of the running executable>/../share/uampc (an installed prefix).
// Throws a usage Error listing the places searched when none does.
std::filesystem::path data_dir();

// Where the data of an embedding program sits (for the Python module: share/uampc of its
// build tree or installed prefix), searched in order in place of the executable's places.
void set_data_dir_candidates(std::vector<std::filesystem::path> dirs);

// data_dir() / name, e.g. data_file("fetch.urdf").
std::filesystem::path data_file(std::string_view name);

}  // namespace uampc
