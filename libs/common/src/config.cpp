#include "trackpick/common/config.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

namespace trackpick {

namespace {
// A map key as text. YAML allows a list, a map or null as a key (`[1, 2]: x`, `? {a: 1}`); our
// files never use one, so it is refused by name instead of escaping as a yaml-cpp conversion
// error without the file.
std::string key_text(const YAML::Node& key, const ConfigNode& map) {
  if (!key.IsScalar()) map.fail("a map key must be a plain name, not a list, a map or null");
  return key.Scalar();
}
}  // namespace

ConfigNode::ConfigNode(YAML::Node node, std::shared_ptr<const std::string> file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

ConfigNode ConfigNode::load_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return load_string(ss.str(), path);
}

ConfigNode ConfigNode::load_string(const std::string& text, const std::string& origin) {
  auto file = std::make_shared<const std::string>(origin);
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsDefined() || root.IsNull()) throw ConfigError(origin, "", "empty document");
    return ConfigNode(root, file, "");
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin, "",
                      fmt::format("malformed YAML at line {}, column {}: {}", e.mark.line + 1,
                                  e.mark.column + 1, e.msg));
  }
}

void ConfigNode::fail(const std::string& message) const {
  throw ConfigError(*file_, path_.empty() ? "<root>" : path_, message);
}

bool ConfigNode::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

ConfigNode ConfigNode::at(const std::string& key) const {
  if (!node_.IsMap()) fail("expected a map with field '" + key + "'");
  const std::string child = path_.empty() ? key : path_ + "." + key;
  YAML::Node n = node_[key];
  if (!n.IsDefined() || n.IsNull()) throw ConfigError(*file_, child, "missing field");
  return ConfigNode(n, file_, child);
}

ConfigNode ConfigNode::at(std::size_t index) const {
  if (!node_.IsSequence()) fail("expected a list");
  const std::string child = fmt::format("{}[{}]", path_, index);
  if (index >= node_.size()) throw ConfigError(*file_, child, "missing list element");
  return ConfigNode(node_[index], file_, child);
}

std::vector<std::pair<std::string, ConfigNode>> ConfigNode::items() const {
  if (!node_.IsMap()) fail("expected a map");
  std::vector<std::pair<std::string, ConfigNode>> out;
  for (const auto& kv : node_) {
    const std::string key = key_text(kv.first, *this);
    out.emplace_back(key, ConfigNode(kv.second, file_, path_.empty() ? key : path_ + "." + key));
  }
  return out;
}

std::vector<ConfigNode> ConfigNode::elements() const {
  if (!node_.IsSequence()) fail("expected a list");
  std::vector<ConfigNode> out;
  for (std::size_t i = 0; i < node_.size(); ++i) out.push_back(at(i));
  return out;
}

void ConfigNode::allow_only(std::initializer_list<const char*> allowed) const {
  if (!node_.IsMap()) fail("expected a map");
  for (const auto& kv : node_) {
    const std::string key = key_text(kv.first, *this);
    bool ok = false;
    for (const char* a : allowed) ok = ok || key == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      throw ConfigError(*file_, path_.empty() ? key : path_ + "." + key,
                        "unknown key (allowed: " + list + ")");
    }
  }
}

double ConfigNode::as_double() const {
  if (!node_.IsScalar()) fail("expected a number");
  const std::string s = node_.Scalar();
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size()) fail("expected a number, got '" + s + "'");
    return v;
  } catch (const std::logic_error&) {
    fail("expected a number, got '" + s + "'");
  }
}

double ConfigNode::as_double(double lo, double hi) const {
  const double v = as_double();
  if (!std::isfinite(v) || v < lo || v > hi)
    fail(fmt::format("value {} out of range [{}, {}]", node_.Scalar(), lo, hi));
  return v;
}

long ConfigNode::as_int(long lo, long hi) const {
  if (!node_.IsScalar()) fail("expected an integer");
  const std::string s = node_.Scalar();
  long v = 0;
  try {
    std::size_t used = 0;
    v = std::stol(s, &used);
    if (used != s.size()) fail("expected an integer, got '" + s + "'");
  } catch (const std::logic_error&) {
    fail("expected an integer, got '" + s + "'");
  }
  if (v < lo || v > hi) fail(fmt::format("value {} out of range [{}, {}]", v, lo, hi));
  return v;
}

bool ConfigNode::as_bool() const {
  if (!node_.IsScalar()) fail("expected true or false");
  const std::string s = node_.Scalar();
  if (s == "true" || s == "True" || s == "yes") return true;
  if (s == "false" || s == "False" || s == "no") return false;
  fail("expected true or false, got '" + s + "'");
}

std::string ConfigNode::as_string() const {
  if (!node_.IsScalar()) fail("expected a string");
  return node_.Scalar();
}

std::string ConfigNode::as_choice(std::initializer_list<const char*> choices) const {
  const std::string s = as_string();
  std::string list;
  for (const char* c : choices) {
    if (s == c) return s;
    list += std::string(list.empty() ? "" : ", ") + c;
  }
  fail("'" + s + "' is not one of: " + list);
}

std::vector<double> ConfigNode::as_doubles(std::size_t expected_size) const {
  if (!node_.IsSequence()) fail("expected a list of numbers");
  if (expected_size != 0 && node_.size() != expected_size)
    fail(fmt::format("expected {} numbers, got {}", expected_size, node_.size()));
  std::vector<double> out;
  for (std::size_t i = 0; i < node_.size(); ++i) {
    const double v = at(i).as_double();
    if (!std::isfinite(v)) at(i).fail("not a finite number");
    out.push_back(v);
  }
  return out;
}

double ConfigNode::get_double(const std::string& key, double lo, double hi, double fallback) const {
  return has(key) ? at(key).as_double(lo, hi) : fallback;
}
long ConfigNode::get_int(const std::string& key, long lo, long hi, long fallback) const {
  return has(key) ? at(key).as_int(lo, hi) : fallback;
}
std::string ConfigNode::get_string(const std::string& key, const std::string& fallback) const {
  return has(key) ? at(key).as_string() : fallback;
}
bool ConfigNode::get_bool(const std::string& key, bool fallback) const {
  return has(key) ? at(key).as_bool() : fallback;
}

}  // namespace trackpick
