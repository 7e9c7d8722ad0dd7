// engine/state_io.hpp -- the bytes of a state, for checkpoints: plain values and vectors
// of them as their in-memory bytes (fixed-size Eigen types included), strings and
// vectors with their lengths. Read back only by the same build on the same machine
// kind (a checkpoint records its format version; see lab/checkpoint.hpp).
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace granlab {

// A type whose bytes are its value: no pointers, nothing to destroy.
template <class T>
concept PlainData = std::is_standard_layout_v<T> && std::is_trivially_destructible_v<T>;

class StateWriter {
 public:
  template <PlainData T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes_.append(p, sizeof(T));
  }
  template <PlainData T>
  void put(const std::vector<T>& v) {
    put<uint64_t>(v.size());
    if (!v.empty()) bytes_.append(reinterpret_cast<const char*>(v.data()), sizeof(T) * v.size());
  }
  void put(const std::string& s) {
    put<uint64_t>(s.size());
    bytes_.append(s);
  }
  // The same call for writing and reading: a field list written once serves both.
  template <class T>
  void field(const T& v) {
    put(v);
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

class StateReader {
 public:
  explicit StateReader(const std::string& bytes) : bytes_(bytes) {}
  template <PlainData T>
  void get(T& v) {
    need(sizeof(T));
    std::memcpy(reinterpret_cast<char*>(&v), bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
  }
  template <PlainData T>
  void get(std::vector<T>& v) {
    uint64_t n = 0;
    get(n);
    if (n > (bytes_.size() - at_) / (sizeof(T) ? sizeof(T) : 1)) throw std::runtime_error("checkpoint: a list runs past the end");
    v.resize(n);
    if (n) {
      std::memcpy(reinterpret_cast<char*>(v.data()), bytes_.data() + at_, sizeof(T) * n);
      at_ += sizeof(T) * n;
    }
  }
  void get(std::string& s) {
    uint64_t n = 0;
    get(n);
    need(n);
    s.assign(bytes_.data() + at_, n);
    at_ += n;
  }
  template <PlainData T>
  T get() {
    T v;
    get(v);
    return v;
  }
  template <class T>
  void field(T& v) {
    get(v);
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  void need(uint64_t n) const {
    if (n > bytes_.size() - at_) throw std::runtime_error("checkpoint: truncated");
  }
  const std::string& bytes_;
  size_t at_ = 0;
};

}  // namespace granlab
