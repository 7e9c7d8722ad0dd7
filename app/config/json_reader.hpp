// app/config/json_reader.hpp -- reading JSON configs into plain structs, with errors that
// name the JSON path (RFC 6901 pointer, e.g. /bodies/3/position) and what was expected.
#pragma once

#include <nlohmann/json.hpp>

#include <Eigen/Dense>

#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>

namespace granlab {

using Json = nlohmann::json;

// Bad input: the message names the path and what was expected. The CLI exits with 2.
struct ConfigError : std::runtime_error {
  ConfigError(const std::string& path, const std::string& what)
      : std::runtime_error(printable(path) + ": " + printable(what)), path(path), detail(what) {}
  std::string path;    // where (a JSON pointer, a file, an option)
  std::string detail;  // what was expected or found, without the path

  // Control characters (a NUL in a key would end what() early) as \u00XX.
  static std::string printable(const std::string& s) {
    std::string out;
    for (unsigned char c : s) {
      if (c >= 0x20 && c != 0x7f) {
        out += static_cast<char>(c);
        continue;
      }
      static const char* hex = "0123456789abcdef";
      out += "\\u00";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
    return out;
  }
};

// A view of one JSON object in a config, with the path that reaches it.
class JsonNode {
 public:
  JsonNode(const Json& j, std::string path) : j_(j), path_(std::move(path)) {}

  const Json& json() const { return j_; }
  const std::string& path() const { return path_; }
  std::string child_path(std::string_view key) const;
  std::string child_path(size_t index) const { return path_ + "/" + std::to_string(index); }

  bool has(const char* key) const { return j_.is_object() && j_.contains(key); }
  JsonNode at(const char* key) const;  // required member
  JsonNode at(size_t index) const;     // array element

  // Errors on any member not in the list (catches misspelt keys).
  void allow_only(std::initializer_list<std::string_view> keys) const;
  void expect_object() const;
  size_t expect_array() const;  // returns the size

  double number(const char* key) const;                   // required
  double number(const char* key, double fallback) const;  // optional
  // A number in [lo, hi] (closed unless open_lo/open_hi).
  double number_in(const char* key, double fallback, double lo, double hi, bool open_lo = false,
                   bool open_hi = false) const;
  long integer(const char* key, long fallback, long lo, long hi) const;
  bool boolean(const char* key, bool fallback) const;
  std::string string(const char* key) const;
  std::string string(const char* key, const std::string& fallback) const;
  // One of the choices, in the message if not.
  std::string choice(const char* key, const std::string& fallback,
                     std::initializer_list<std::string_view> choices) const;
  Eigen::Vector3d vec3(const char* key, const Eigen::Vector3d& fallback) const;
  Eigen::Vector4d vec4(const char* key, const Eigen::Vector4d& fallback) const;

  double as_number() const;

  [[noreturn]] void fail(const std::string& what) const { throw ConfigError(path_, what); }

 private:
  const Json& j_;
  std::string path_;
};

// Reads a file as JSON; a missing file or a syntax error is a ConfigError.
Json read_json_file(const std::string& file);

}  // namespace granlab
