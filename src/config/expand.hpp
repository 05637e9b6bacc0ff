// The command line and the sweep: `--set` overrides applied to the parsed file, and the
// sweep expanded into grid points. The file is parsed once, and the tree of grid point 0
// is built once (sharing the base tree, copying only the maps on the way to its axis
// values). Every other grid point has the same shape and differs only in the values at the
// axis keys: it is read over point 0's tree with those values laid over it (Overlay), so
// its cost does not grow with the grid, and every error still names the place in the file
// (or the --set argument) where the offending value was written.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "config/yaml_reader.hpp"

namespace uampc::config {

std::string override_text(const Override& o);
YAML::Node load_override_value(const Override& o);

// Sets `key` (dot-separated) to `value`, creating the maps on the way. `origin` is
// recorded for the key and `created` for the maps made here.
void set_path(Tree& t, const std::string& key, const YAML::Node& value, const std::string& origin,
              const std::string& created, const std::string& what);

// Schema: every key of the tree is known, sections are maps, no key is given twice.
// (Entries with user-chosen names are checked by their section's reader.)
void check_section(const Reader& r, const YAML::Node& node, const std::string& path);

struct Axis {
  std::string key;
  std::vector<std::string> texts;  // values as written
  std::string origin;              // "--set ..." when the values came from the command line
  std::optional<Override> single;  // --set key=value replacing the axis
  std::string location;            // where the axis is declared
};

// A value the file may leave out but the command line may modify: inserted into the tree,
// marked kDefaultOrigin, before the overrides. `yaml` is the value as YAML text. With
// `depends_on`, it is inserted only when that default was, and dropped again when the
// command line replaces that default as a whole (a default baseline names a default
// controller).
struct TreeDefault {
  std::string key;
  std::string yaml;
  std::string depends_on;
};

class Expansion {
 public:
  // `file` is the parsed file, already checked on its own; it becomes the base tree.
  Expansion(std::string name, fs::path dir, Tree file, const std::vector<Override>& overrides,
            const std::vector<TreeDefault>& defaults);

  const std::vector<Axis>& axes() const { return axes_; }
  std::size_t points() const { return points_; }

  // The tree of grid point 0, built once.
  const Tree& first() const { return first_; }
  // Grid point `index` (the last axis varies fastest): its coordinates, and the value of
  // each axis there, to lay over the tree of grid point 0.
  std::vector<Overlay> point(std::size_t index, std::vector<GridCoordinate>& coordinates) const;

  // Grid point 0 with every swept key that has a value of its own in the tree (the file
  // or a --set below the axis) set back to that value, so that the value is checked like
  // any other; nullopt when no axis has one.
  std::optional<Tree> base_values() const;

 private:
  std::vector<std::size_t> digits(std::size_t index) const;
  Tree build(std::size_t index) const;
  void apply(Tree& t, const Override& o);
  void read_axes(const Tree& t);
  void check_plain_against_axes();

  std::string name_;
  fs::path dir_;
  std::vector<Override> sweep_overrides_, plain_;
  std::vector<std::size_t> plain_at_;  // the position of each of plain_ on the command line
  std::map<std::string, std::string> axis_origin_;
  // The position on the command line of the last --set sweep.KEY=... of each axis, and of
  // the last --set sweep=...: a plain --set of a swept key replaces the axis only when given
  // after it.
  std::map<std::string, std::size_t> axis_set_at_;
  std::optional<std::size_t> sweep_set_at_;
  std::vector<Axis> axes_;
  std::size_t points_ = 1;
  Tree base_;  // the file with the defaults and the command line, before the axes
  std::vector<std::vector<YAML::Node>> values_;  // per axis, its values as nodes
  Tree first_;  // grid point 0
};

// How many maps the expansion has copied so far, in this process (the copies that keep
// the base tree unchanged while a grid point sets its values): a measure of the work per
// grid point that tests hold to a bound independent of the size of the grid.
std::size_t copied_maps();

}  // namespace uampc::config
