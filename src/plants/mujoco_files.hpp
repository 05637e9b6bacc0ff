// The files MuJoCo reads when it loads an MJCF model: the model, every file it includes
// (<include file>, recursively) and every asset file it names (<mesh>, <skin>, <hfield>
// and <texture> files), so that the experiment's identity covers each of them by content
// (config/identity.hpp). The names are resolved as MuJoCo 2.2 resolves them: an include
// relative to the directory of the model given to MuJoCo (also in a nested include; an
// included file's own directory is tried when nothing lies there, as later MuJoCo
// versions do), an asset relative to compiler.meshdir (meshes, skins, height fields) or
// compiler.texturedir (textures), themselves relative to the model's directory, with
// compiler.strippath honoured. A file included twice, or a cycle of includes, is listed
// once (MuJoCo refuses it when it loads the model).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace uampc {

struct MujocoModelFile {
  std::filesystem::path path;  // where MuJoCo reads it
  std::string name;            // relative to the model's directory (absolute outside it)
};

// The model's own file is not in the list: every other file, in the order the model names
// them. A file that cannot be read or parsed lists nothing more below it (MuJoCo refuses
// such a model when it loads it).
std::vector<MujocoModelFile> mujoco_model_files(const std::filesystem::path& model);

}  // namespace uampc
