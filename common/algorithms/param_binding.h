// ParamBinding<Config>: a trainer's parameter declarations bound to the fields of its config
// struct. Each parameter is named once, where it is declared; the same declaration reads it back
// into its field, and the field's type chooses the declaration's type at compile time, so a name
// or a type that differs between declaring and reading cannot happen. Defaults are the config
// struct's own member initializers (the values of `Config{}`), so they are written once too.
//
//   ParamBinding<QLearningConfig> b;
//   b.Real("alpha", &QLearningConfig::alpha, Interval::OpenClosed(0, 1), "learning rate")
//    .Int("bins", &QLearningConfig::bins, 2, 1000, "bins per state dimension");
//   info.params = b.specs();
//   QLearningConfig c = b.Read(resolved_params);
//
// Header-only. A binding is built once and then only read: safe to share between threads.
#ifndef MCSWEEP_COMMON_ALGORITHMS_PARAM_BINDING_H_
#define MCSWEEP_COMMON_ALGORITHMS_PARAM_BINDING_H_

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "common/params.h"

namespace mcsweep {

template <typename Config>
class ParamBinding {
 public:
  ParamBinding& Real(std::string name, double Config::*field, Interval range, std::string help) {
    Add(DoubleParam(name, Config{}.*field, range, std::move(help)),
        [name, field](const ParamSet& p, Config& c) { c.*field = p.Double(name); });
    return *this;
  }
  // For an int or int64_t field; an int field's `hi` must fit an int.
  template <typename I>
  ParamBinding& Int(std::string name, I Config::*field, int64_t lo, int64_t hi, std::string help) {
    static_assert(std::is_same_v<I, int> || std::is_same_v<I, int64_t>);
    Add(IntParam(name, static_cast<int64_t>(Config{}.*field), lo, hi, std::move(help)),
        [name, field](const ParamSet& p, Config& c) { c.*field = static_cast<I>(p.Int(name)); });
    return *this;
  }
  ParamBinding& Bool(std::string name, bool Config::*field, std::string help) {
    Add(BoolParam(name, Config{}.*field, std::move(help)),
        [name, field](const ParamSet& p, Config& c) { c.*field = p.Bool(name); });
    return *this;
  }
  // A choice among named values of the field's type; the default is the name of `Config{}`'s.
  template <typename T>
  ParamBinding& Choice(std::string name, T Config::*field,
                       std::vector<std::pair<std::string, T>> choices, std::string help) {
    std::vector<std::string> names;
    std::string default_name = choices.front().first;
    for (const auto& [choice, value] : choices) {
      names.push_back(choice);
      if (value == Config{}.*field) default_name = choice;
    }
    Add(ChoiceParam(name, default_name, std::move(names), std::move(help)),
        [name, field, choices](const ParamSet& p, Config& c) {
          for (const auto& [choice, value] : choices) {
            if (choice == p.Choice(name)) c.*field = value;
          }
        });
    return *this;
  }
  // Layer sizes and the like: a list of ints, each in [lo, hi].
  ParamBinding& IntList(std::string name, std::vector<int> Config::*field, int lo, int hi,
                        std::string help) {
    const Config config{};
    const std::vector<int>& defaults = config.*field;
    Add(IntListParam(name, std::vector<int64_t>(defaults.begin(), defaults.end()), lo, hi,
                     std::move(help)),
        [name, field](const ParamSet& p, Config& c) {
          const std::vector<int64_t>& list = p.IntList(name);
          (c.*field).assign(list.begin(), list.end());
        });
    return *this;
  }
  // The parameters of a member struct, declared by its own binding.
  template <typename Sub>
  ParamBinding& Include(Sub Config::*member, const ParamBinding<Sub>& sub) {
    for (const ParamSpec& spec : sub.specs()) specs_.push_back(spec);
    readers_.push_back([member, sub](const ParamSet& p, Config& c) { c.*member = sub.Read(p); });
    return *this;
  }
  // A parameter with no field here (read by someone else, as the runner reads "episodes").
  ParamBinding& Declare(ParamSpec spec) {
    specs_.push_back(std::move(spec));
    return *this;
  }

  // Marks parameters declared above as ones a run takes new values of between episodes
  // (ParamSpec::can_change); the trainer's Mutate() applies them. A name not declared is a bug.
  ParamBinding& Changeable(std::initializer_list<const char*> names) {
    for (const char* name : names) {
      bool found = false;
      for (ParamSpec& spec : specs_) {
        if (spec.name == name) spec.can_change = found = true;
      }
      if (!found) throw std::logic_error(std::string("no parameter to mark changeable: ") + name);
    }
    return *this;
  }

  // Marks parameters declared above as read only where `param` has one of `values`
  // (ParamSpec::only_when). A name not declared is a bug.
  ParamBinding& OnlyWhen(std::initializer_list<const char*> names, std::string param,
                         std::vector<ParamValue> values) {
    for (const char* name : names) {
      bool found = false;
      for (ParamSpec& spec : specs_) {
        if (spec.name != name) continue;
        spec.only_when.push_back({param, values});
        found = true;
      }
      if (!found) throw std::logic_error(std::string("no parameter to condition: ") + name);
    }
    return *this;
  }

  const std::vector<ParamSpec>& specs() const { return specs_; }

  // Precondition: `params` was resolved against specs().
  Config Read(const ParamSet& params) const {
    Config c;
    for (const auto& read : readers_) read(params, c);
    return c;
  }

 private:
  void Add(ParamSpec spec, std::function<void(const ParamSet&, Config&)> read) {
    specs_.push_back(std::move(spec));
    readers_.push_back(std::move(read));
  }

  std::vector<ParamSpec> specs_;
  std::vector<std::function<void(const ParamSet&, Config&)>> readers_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_ALGORITHMS_PARAM_BINDING_H_
