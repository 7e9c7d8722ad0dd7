#include "json_reader.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace granlab {

namespace {

std::string type_name(const Json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}

std::string escape_pointer_token(std::string_view key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

}  // namespace

std::string JsonNode::child_path(std::string_view key) const {
  return path_ + "/" + escape_pointer_token(key);
}

void JsonNode::expect_object() const {
  if (!j_.is_object()) fail("expected an object, found " + type_name(j_));
}

size_t JsonNode::expect_array() const {
  if (!j_.is_array()) fail("expected an array, found " + type_name(j_));
  return j_.size();
}

JsonNode JsonNode::at(const char* key) const {
  expect_object();
  if (!j_.contains(key)) throw ConfigError(child_path(key), "required key is missing");
  return JsonNode(j_.at(key), child_path(key));
}

JsonNode JsonNode::at(size_t index) const {
  expect_array();
  if (index >= j_.size()) throw ConfigError(child_path(index), "index out of range");
  return JsonNode(j_.at(index), child_path(index));
}

void JsonNode::allow_only(std::initializer_list<std::string_view> keys) const {
  expect_object();
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    bool known = false;
    for (std::string_view k : keys) known = known || it.key() == k;
    if (!known) {
      std::string list;
      for (std::string_view k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
      throw ConfigError(child_path(it.key()), "unknown key (expected one of: " + list + ")");
    }
  }
}

double JsonNode::as_number() const {
  if (!j_.is_number()) fail("expected a number, found " + type_name(j_));
  const double v = j_.get<double>();
  if (!std::isfinite(v)) fail("expected a finite number");
  return v;
}

double JsonNode::number(const char* key) const { return at(key).as_number(); }

double JsonNode::number(const char* key, double fallback) const {
  return has(key) ? number(key) : fallback;
}

double JsonNode::number_in(const char* key, double fallback, double lo, double hi, bool open_lo,
                           bool open_hi) const {
  const double v = number(key, fallback);
  const bool ok_lo = open_lo ? v > lo : v >= lo;
  const bool ok_hi = open_hi ? v < hi : v <= hi;
  if (!ok_lo || !ok_hi) {
    std::ostringstream msg;
    msg << "expected a number in " << (open_lo ? "(" : "[") << lo << ", " << hi
        << (open_hi ? ")" : "]") << ", found " << v;
    throw ConfigError(child_path(key), msg.str());
  }
  return v;
}

long JsonNode::integer(const char* key, long fallback, long lo, long hi) const {
  if (!has(key)) return fallback;
  const JsonNode n = at(key);
  if (!n.json().is_number_integer() && !(n.json().is_number() && std::floor(n.as_number()) == n.as_number()))
    n.fail("expected an integer, found " + type_name(n.json()));
  const double v = n.json().get<double>();
  if (v < lo || v > hi) {
    std::ostringstream msg;
    msg << "expected an integer in [" << lo << ", " << hi << "], found " << v;
    n.fail(msg.str());
  }
  return static_cast<long>(v);
}

bool JsonNode::boolean(const char* key, bool fallback) const {
  if (!has(key)) return fallback;
  const JsonNode n = at(key);
  if (!n.json().is_boolean()) n.fail("expected true or false, found " + type_name(n.json()));
  return n.json().get<bool>();
}

std::string JsonNode::string(const char* key) const {
  const JsonNode n = at(key);
  if (!n.json().is_string()) n.fail("expected a string, found " + type_name(n.json()));
  return n.json().get<std::string>();
}

std::string JsonNode::string(const char* key, const std::string& fallback) const {
  return has(key) ? string(key) : fallback;
}

std::string JsonNode::choice(const char* key, const std::string& fallback,
                             std::initializer_list<std::string_view> choices) const {
  const std::string v = string(key, fallback);
  std::string list;
  for (std::string_view c : choices) {
    if (v == c) return v;
    list += (list.empty() ? "" : ", ") + std::string(c);
  }
  throw ConfigError(child_path(key), "expected one of " + list + ", found \"" + v + "\"");
}

Eigen::Vector3d JsonNode::vec3(const char* key, const Eigen::Vector3d& fallback) const {
  if (!has(key)) return fallback;
  const JsonNode n = at(key);
  if (n.expect_array() != 3) n.fail("expected an array of 3 numbers");
  return {n.at(size_t{0}).as_number(), n.at(size_t{1}).as_number(), n.at(size_t{2}).as_number()};
}

Eigen::Vector4d JsonNode::vec4(const char* key, const Eigen::Vector4d& fallback) const {
  if (!has(key)) return fallback;
  const JsonNode n = at(key);
  if (n.expect_array() != 4) n.fail("expected an array of 4 numbers");
  Eigen::Vector4d v;
  for (size_t i = 0; i < 4; ++i) v[i] = n.at(i).as_number();
  return v;
}

Json read_json_file(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError(file, "cannot open the file");
  // While parsing: the path of what is being read, to name a repeated key (JSON leaves
  // its meaning open; nlohmann keeps the last, which would hide a typo'd override) and
  // to stop a nesting deeper than any config needs before it is built.
  struct Level {
    bool array;
    long index = -1;
    std::string key;
    std::vector<std::string> keys;
  };
  std::vector<Level> levels;
  auto path = [&] {
    std::string p;
    for (const Level& l : levels) p += "/" + (l.array ? std::to_string(l.index) : escape_pointer_token(l.key));
    return p;
  };
  auto element = [&] {
    if (!levels.empty() && levels.back().array) ++levels.back().index;
  };
  constexpr int kMaxDepth = 64;
  const Json::parser_callback_t check = [&](int depth, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start:
      case Json::parse_event_t::array_start:
        element();
        if (depth >= kMaxDepth)
          throw ConfigError(file + " at " + path(), "nested deeper than " + std::to_string(kMaxDepth) + " levels: not a granlab config");
        levels.push_back({event == Json::parse_event_t::array_start, -1, {}, {}});
        break;
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        levels.pop_back();
        break;
      case Json::parse_event_t::key: {
        Level& l = levels.back();
        const std::string k = parsed.get<std::string>();
        for (const std::string& seen : l.keys)
          if (seen == k) {
            l.key = k;
            throw ConfigError(file + " at " + path(), "this key appears twice in its object");
          }
        l.keys.push_back(k);
        l.key = k;
        break;
      }
      case Json::parse_event_t::value:
        element();
        break;
    }
    return true;
  };
  try {
    return Json::parse(in, check);
  } catch (const Json::exception& e) {
    // syntax errors, and numbers beyond a double (1e309)
    throw ConfigError(file, std::string("not valid JSON: ") + e.what());
  }
}

}  // namespace granlab
