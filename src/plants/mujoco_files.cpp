#include "plants/mujoco_files.hpp"

#include <strings.h>

#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include <tinyxml.h>

namespace uampc {

namespace fs = std::filesystem;

namespace {

bool named(const TiXmlElement& e, const char* name) { return strcasecmp(e.Value(), name) == 0; }

std::string attribute(const TiXmlElement& e, const char* name) {
  const char* v = e.Attribute(name);
  return v ? v : "";
}

// The file parsed into `doc`; false when it cannot be read or is not XML.
bool parse(const fs::path& file, TiXmlDocument& doc) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  std::ostringstream s;
  s << in.rdbuf();
  doc.Parse(s.str().c_str());
  return !doc.Error() && doc.RootElement();
}

// One asset file as the model names it, resolved once every compiler element is known.
struct Asset {
  bool texture = false;  // compiler.texturedir, else compiler.meshdir
  std::string file;
};

class Lister {
 public:
  explicit Lister(const fs::path& model) : model_dir_(model.parent_path()) {
    // MuJoCo 2.2 joins the model's directory and the include's name as text.
    dir_text_ = model_dir_.empty() ? std::string() : model_dir_.string() + "/";
    seen_.insert(model.lexically_normal().string());
  }

  void model(const fs::path& file) {
    TiXmlDocument doc;
    if (parse(file, doc)) element(*doc.RootElement(), model_dir_);
  }

  std::vector<MujocoModelFile> finish() {
    for (const auto& a : assets_) {
      std::string file = a.file;
      if (strippath_) file = fs::path(file).filename().string();
      const std::string& dir = a.texture ? (texturedir_ ? *texturedir_ : assetdir_) : (meshdir_ ? *meshdir_ : assetdir_);
      fs::path full;
      if (fs::path(file).is_absolute()) full = file;
      else if (fs::path(dir).is_absolute()) full = fs::path(dir) / file;
      else full = model_dir_ / dir / file;
      add(full);
    }
    return std::move(out_);
  }

 private:
  void element(const TiXmlElement& e, const fs::path& own_dir) {
    if (named(e, "include")) return include(e, own_dir);
    if (named(e, "compiler")) {
      // Every compiler element counts, a later one overriding what it sets.
      if (e.Attribute("meshdir")) meshdir_ = attribute(e, "meshdir");
      if (e.Attribute("texturedir")) texturedir_ = attribute(e, "texturedir");
      if (e.Attribute("assetdir")) assetdir_ = attribute(e, "assetdir");
      if (e.Attribute("strippath")) strippath_ = attribute(e, "strippath") == "true";
    } else if (named(e, "mesh") || named(e, "skin") || named(e, "hfield")) {
      if (e.Attribute("file")) assets_.push_back({false, attribute(e, "file")});
    } else if (named(e, "texture")) {
      for (const char* a : {"file", "fileright", "fileleft", "fileup", "filedown", "filefront", "fileback"})
        if (e.Attribute(a)) assets_.push_back({true, attribute(e, a)});
    }
    for (const TiXmlElement* c = e.FirstChildElement(); c; c = c->NextSiblingElement()) element(*c, own_dir);
  }

  void include(const TiXmlElement& e, const fs::path& own_dir) {
    const std::string name = attribute(e, "file");
    if (name.empty()) return;
    fs::path full = dir_text_ + name;
    if (!fs::exists(full) && !fs::path(name).is_absolute() && !own_dir.empty()) {
      const fs::path relative = own_dir / name;
      if (fs::exists(relative)) full = relative;
    }
    if (!add(full)) return;  // included before: MuJoCo refuses the model
    // The included file's root element is left out, its children are the model's.
    TiXmlDocument doc;
    if (!parse(full, doc)) return;
    for (const TiXmlElement* c = doc.RootElement()->FirstChildElement(); c; c = c->NextSiblingElement())
      element(*c, full.parent_path());
  }

  // Lists `full` unless it is listed already; false when it was.
  bool add(const fs::path& full) {
    const fs::path normal = full.lexically_normal();
    if (!seen_.insert(normal.string()).second) return false;
    // Relative to the model's directory when it lies in it, so that the names stay when the
    // model's tree moves; else the path as resolved.
    fs::path name = normal.lexically_relative(model_dir_.lexically_normal());
    if (name.empty() || *name.begin() == "..") name = normal;
    out_.push_back({full, name.generic_string()});
    return true;
  }

  fs::path model_dir_;
  std::string dir_text_;
  std::optional<std::string> meshdir_, texturedir_;
  std::string assetdir_;
  bool strippath_ = false;
  std::vector<Asset> assets_;
  std::set<std::string> seen_;
  std::vector<MujocoModelFile> out_;
};

}  // namespace

std::vector<MujocoModelFile> mujoco_model_files(const fs::path& model) {
  Lister l(model);
  l.model(model);
  return l.finish();
}

}  // namespace uampc
