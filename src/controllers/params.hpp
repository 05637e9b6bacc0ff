// A controller kind's parameters, declared once beside the kind. Each row binds a key of
// `controllers.NAME` (its type, range and doc line) to a member of the kind's settings
// struct P; the default is the member's initialiser in P. From that one declaration come
// the parameter table the config layer reads, checks and dumps (ParamSpec, registry.hpp)
// and the typed settings the kind's factory receives: a key bound to a member of another
// type does not compile, and a spec is read into P by the same rows that made its table.
#pragma once

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "controllers/registry.hpp"
#include "controllers/spec.hpp"

namespace uampc {

template <typename P>
class ParamTable {
 public:
  struct Row {
    ParamSpec spec;  // fallback: the member's value in P{}
    std::function<void(P&, const ParamValue&)> set;
    std::function<ParamValue(const P&)> get;
  };

  ParamTable& real(std::string name, double P::*m, double min, double max, std::string doc) {
    return add(ParamSpec{std::move(name), ParamType::real, {}, {}, min, max, std::move(doc)},
               [m](P& p, const ParamValue& v) { p.*m = std::get<double>(v); },
               [m](const P& p) -> ParamValue { return p.*m; });
  }

  ParamTable& integer(std::string name, int P::*m, int min, int max, std::string doc) {
    return add(ParamSpec{std::move(name), ParamType::integer, {}, {}, static_cast<double>(min),
                         static_cast<double>(max), std::move(doc)},
               [m](P& p, const ParamValue& v) { p.*m = static_cast<int>(std::get<long long>(v)); },
               [m](const P& p) -> ParamValue { return static_cast<long long>(p.*m); });
  }

  ParamTable& boolean(std::string name, bool P::*m, std::string doc) {
    return add(ParamSpec{std::move(name), ParamType::boolean, {}, {}, 0, 0, std::move(doc)},
               [m](P& p, const ParamValue& v) { p.*m = std::get<bool>(v); },
               [m](const P& p) -> ParamValue { return p.*m; });
  }

  // An enum member, written in the file as one of the choices' names.
  template <typename E>
  ParamTable& choice(std::string name, E P::*m, std::vector<std::pair<std::string, E>> choices, std::string doc) {
    std::vector<std::string> names;
    for (const auto& c : choices) names.push_back(c.first);
    const auto shared = std::make_shared<const std::vector<std::pair<std::string, E>>>(std::move(choices));
    const std::string key = name;
    return add(
        ParamSpec{std::move(name), ParamType::choice, {}, std::move(names), 0, 0, std::move(doc)},
        [m, shared, key](P& p, const ParamValue& v) {
          for (const auto& [text, value] : *shared)
            if (text == std::get<std::string>(v)) {
              p.*m = value;
              return;
            }
          throw std::logic_error("parameter " + key + ": '" + std::get<std::string>(v) + "' is not one of its choices");
        },
        [m, shared, key](const P& p) -> ParamValue {
          for (const auto& [text, value] : *shared)
            if (value == p.*m) return text;
          throw std::logic_error("parameter " + key + ": a value without a name among its choices");
        });
  }

  ParamTable& belief(std::string name, BeliefSpec P::*m, std::string doc) {
    return add(ParamSpec{std::move(name), ParamType::belief, {}, {}, 0, 0, std::move(doc)},
               [m](P& p, const ParamValue& v) { p.*m = std::get<BeliefSpec>(v); },
               [m](const P& p) -> ParamValue { return p.*m; });
  }

  // The rows of a nested settings struct (a member of P), as keys `prefix.key`: the
  // `pose: {...}` group of the MPC kinds.
  template <typename G>
  ParamTable& group(const std::string& prefix, G P::*m, const ParamTable<G>& inner) {
    for (const auto& r : inner.rows()) {
      ParamSpec s = r.spec;
      s.name = prefix + "." + s.name;
      rows_.push_back(Row{std::move(s), [m, set = r.set](P& p, const ParamValue& v) { set(p.*m, v); },
                          [m, get = r.get](const P& p) { return get(p.*m); }});
      check_unique();
    }
    return *this;
  }

  const std::vector<Row>& rows() const { return rows_; }

  // The table the config layer reads, checks and dumps, in declaration order.
  std::vector<ParamSpec> specs() const {
    std::vector<ParamSpec> out;
    for (const auto& r : rows_) out.push_back(r.spec);
    return out;
  }

  // The typed settings of a spec whose parameters came from specs() (the config layer fills
  // every declared one); a missing or mistyped value is a programming error.
  P read(const ControllerSpec& spec) const {
    P p{};
    for (const auto& r : rows_) {
      const ParamValue* v = spec.find(r.spec.name);
      if (!v) throw std::logic_error("controller " + spec.name + ": parameter " + r.spec.name + " is not in the spec");
      r.set(p, *v);
    }
    return p;
  }

  // The parameter values of typed settings, in declaration order.
  std::vector<std::pair<std::string, ParamValue>> write(const P& p) const {
    std::vector<std::pair<std::string, ParamValue>> out;
    for (const auto& r : rows_) out.emplace_back(r.spec.name, r.get(p));
    return out;
  }

 private:
  ParamTable& add(ParamSpec spec, std::function<void(P&, const ParamValue&)> set,
                  std::function<ParamValue(const P&)> get) {
    spec.fallback = get(P{});
    rows_.push_back(Row{std::move(spec), std::move(set), std::move(get)});
    check_unique();
    return *this;
  }
  void check_unique() const {
    for (std::size_t i = 0; i + 1 < rows_.size(); ++i)
      if (rows_[i].spec.name == rows_.back().spec.name)
        throw std::logic_error("parameter " + rows_.back().spec.name + " is declared twice");
  }

  std::vector<Row> rows_;
};

// A kind from its declaration: `make(name, settings, context)` builds a controller from the
// typed settings. The kind's `reread` reads a spec into P and writes it back, which a test
// runs over every kind.
template <typename P, typename Make>
ControllerKind define_kind(std::string kind, std::string summary, ParamTable<P> table, Make make) {
  ControllerKind k;
  k.kind = std::move(kind);
  k.summary = std::move(summary);
  k.params = table.specs();
  const auto shared = std::make_shared<const ParamTable<P>>(std::move(table));
  k.make = [shared, make](const ControllerSpec& spec, const ControllerContext& context) {
    return make(spec.name, shared->read(spec), context);
  };
  k.reread = [shared](const ControllerSpec& spec) { return shared->write(shared->read(spec)); };
  return k;
}

}  // namespace uampc
