#pragma once
/// @file Strict YAML reading: every error names the file, the key path and the allowed range;
/// unknown keys are refused. Used by every loader (robot, cell, databases).
#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "trackpick/common/error.hpp"

namespace trackpick {

/// A YAML node that knows where it came from (file and key path).
class ConfigNode {
 public:
  /// Parse a YAML file. @throws ConfigError naming the file when unreadable or malformed.
  static ConfigNode load_file(const std::string& path);
  /// Parse YAML text; `origin` names it in errors.
  static ConfigNode load_string(const std::string& text, const std::string& origin);

  ConfigNode(YAML::Node node, std::shared_ptr<const std::string> file, std::string path);

  const std::string& file() const { return *file_; }
  const std::string& path() const { return path_; }
  const YAML::Node& yaml() const { return node_; }
  bool is_map() const { return node_.IsMap(); }
  bool is_sequence() const { return node_.IsSequence(); }
  bool has(const std::string& key) const;
  std::size_t size() const { return node_.size(); }

  /// Child of a map; @throws ConfigError "missing field" when absent.
  ConfigNode at(const std::string& key) const;
  /// Element of a sequence.
  ConfigNode at(std::size_t index) const;
  /// Children of a map in file order (key, node).
  std::vector<std::pair<std::string, ConfigNode>> items() const;
  /// Elements of a sequence; @throws when not a sequence.
  std::vector<ConfigNode> elements() const;

  /// Refuse keys other than `allowed` (names the first unknown key and lists the allowed ones).
  void allow_only(std::initializer_list<const char*> allowed) const;

  double as_double() const;
  /// Double in [lo, hi] (inclusive); NaN and infinities are refused.
  double as_double(double lo, double hi) const;
  long as_int(long lo, long hi) const;
  bool as_bool() const;
  std::string as_string() const;
  /// One of the `choices`.
  std::string as_choice(std::initializer_list<const char*> choices) const;
  std::vector<double> as_doubles(std::size_t expected_size = 0) const;

  double get_double(const std::string& key, double lo, double hi) const {
    return at(key).as_double(lo, hi);
  }
  double get_double(const std::string& key, double lo, double hi, double fallback) const;
  long get_int(const std::string& key, long lo, long hi) const { return at(key).as_int(lo, hi); }
  long get_int(const std::string& key, long lo, long hi, long fallback) const;
  std::string get_string(const std::string& key) const { return at(key).as_string(); }
  std::string get_string(const std::string& key, const std::string& fallback) const;
  bool get_bool(const std::string& key, bool fallback) const;

  /// Throw a ConfigError about this node.
  [[noreturn]] void fail(const std::string& message) const;

 private:
  YAML::Node node_;
  std::shared_ptr<const std::string> file_;
  std::string path_;
};

}  // namespace trackpick
