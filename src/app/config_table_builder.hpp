#pragma once
// Builds the configuration table (walker/app/config_table.hpp). Only the config_keys_*.cpp
// files use it, one per group of sections; a key reads as its line of the file would:
//
//   b.section("robot", "Robot + patient as the controller's model sees them (SPEC §3).");
//   auto robot = b.keysOf([](auto& c) -> auto& { return c.robot; });
//   robot.key("robot_mass_kg", &model::RobotParams::robot_mass_kg).positive().unit("kg").doc("M");
//
// The member pointer fixes the key's type; its default is the member's initialiser.
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "walker/app/config_table.hpp"

namespace walker::app::table {

/// A section comment's first line that sets a group of sections apart.
inline const std::string kRule(93, '-');

/// The key just declared; each call refines it.
class KeyRef {
 public:
  KeyRef(ConfigTable& t, std::size_t index) : t_(t), i_(index) {}
  KeyRef& range(const Range& r);
  KeyRef& positive() { return range(Range::positive()); }
  KeyRef& nonNegative() { return range(Range::nonNegative()); }
  KeyRef& closed(double lo, double hi) { return range(Range::closed(lo, hi)); }
  KeyRef& leftOpen(double lo, double hi) { return range(Range::leftOpen(lo, hi)); }
  KeyRef& oneOf(std::vector<std::string> values);
  KeyRef& nonEmpty();
  /// A file or folder: a relative one is taken from the configuration file's folder.
  KeyRef& path();
  KeyRef& unit(std::string u);
  KeyRef& doc(std::string d);
  KeyRef& note(std::string n);
  KeyRef& reloadable();

 private:
  ConfigKey& key() { return t_.keys[i_]; }
  ConfigTable& t_;
  std::size_t i_;
};

/// Keys of one section that live in one struct S of WalkerConfig, reached by `Access` (a
/// generic lambda, called on a WalkerConfig& to write and on a const one to read).
template <class S, class Access>
class Keys {
 public:
  Keys(ConfigTable& t, std::string section, Access access)
      : t_(t), section_(std::move(section)), access_(access) {}

  template <class T>
  KeyRef key(std::string_view leaf, T S::*member) {
    ConfigKey k;
    k.name = section_ + "." + std::string(leaf);
    const Access a = access_;
    k.field =
        ConfigField<T>{[a, member](WalkerConfig& c) -> T& { return a(c).*member; },
                       [a, member](const WalkerConfig& c) -> const T& { return a(c).*member; }};
    t_.keys.push_back(std::move(k));
    return {t_, t_.keys.size() - 1};
  }

  /// Another name of the setting of the key `of` (the same member): read, never written, and
  /// refused when both are given.
  template <class T>
  KeyRef alias(std::string_view leaf, T S::*member, std::string of) {
    KeyRef k = key(leaf, member);
    t_.keys.back().alias_of = std::move(of);
    return k;
  }

 private:
  ConfigTable& t_;
  std::string section_;
  Access access_;
};

class Builder {
 public:
  explicit Builder(ConfigTable& t) : t_(t) {}
  /// Starts [name]: `doc` is the comment block above its header, `note` the comment beside it.
  void section(std::string name, std::string doc = {}, std::string note = {});
  /// The current section's keys held by the struct `access` returns; `access` is a generic
  /// lambda, [](auto& c) -> auto& { return c.sim.patient; }, so that it serves both constness.
  template <class Access>
  auto keysOf(Access access) {
    using S = std::remove_reference_t<decltype(access(std::declval<WalkerConfig&>()))>;
    return Keys<S, Access>(t_, current_, access);
  }

 private:
  ConfigTable& t_;
  std::string current_;
};

// The table's parts, in file order.
void addModelKeys(Builder& b);   // robot, limits, loop, path, controllers (config_keys_model)
void addSimKeys(Builder& b);     // sim (config_keys_sim)
void addActiveKeys(Builder& b);  // active, psr, fall (config_keys_active)
void addHalKeys(Builder& b);     // hal, walkersim (config_keys_hal)
void addDaemonKeys(Builder& b);  // supervisor, join, stop, daemon (config_keys_daemon)

}  // namespace walker::app::table
