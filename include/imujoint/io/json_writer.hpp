#pragma once
/// \file
/// JSON output without a dependency (the core and io stay Eigen-only): the
/// simulator's truth.json and any other small machine-readable summary.
#include <cstdint>
#include <string>
#include <vector>

#include "imujoint/core/types.hpp"
#include "imujoint/io/csv_text.hpp"

namespace imujoint::io {

/// A small JSON emitter: keys in insertion order, numbers in their shortest
/// round-trip form, small numeric arrays on one line. Keys and strings must be
/// plain ASCII identifiers (no escaping is done).
class JsonWriter {
public:
  JsonWriter& open(const char* key = nullptr) { return begin(key, '{', false); }
  JsonWriter& openArray(const char* key = nullptr, bool oneLine = false) { return begin(key, '[', oneLine); }
  JsonWriter& close() { return end('}'); }
  JsonWriter& closeArray() { return end(']'); }
  JsonWriter& num(const char* key, double v) {
    item(key);
    csvtext::appendShortest(s_, v);
    return *this;
  }
  JsonWriter& num(double v) { return num(nullptr, v); }
  JsonWriter& integer(const char* key, std::int64_t v) {
    item(key);
    csvtext::appendInt(s_, v);
    return *this;
  }
  JsonWriter& str(const char* key, const std::string& v) {
    item(key);
    s_ += '"';
    s_ += v;  // only fixed ASCII identifiers are written
    s_ += '"';
    return *this;
  }
  JsonWriter& boolean(const char* key, bool v) {
    item(key);
    s_ += v ? "true" : "false";
    return *this;
  }
  JsonWriter& vec(const char* key, const Vec3<double>& v, double scale = 1.0) {
    openArray(key, true);
    for (int i = 0; i < 3; ++i) num(v[i] * scale);
    return closeArray();
  }
  JsonWriter& mat(const char* key, const Mat3<double>& m) {
    openArray(key, true);
    for (int r = 0; r < 3; ++r) {
      openArray(nullptr, true);
      for (int c = 0; c < 3; ++c) num(m(r, c));
      closeArray();
    }
    return closeArray();
  }
  JsonWriter& quat(const char* key, const Quat<double>& q) {
    openArray(key, true);
    num(q.w()).num(q.x()).num(q.y()).num(q.z());
    return closeArray();
  }
  std::string text() const { return s_ + "\n"; }

private:
  JsonWriter& begin(const char* key, char c, bool oneLine) {
    item(key);
    s_ += c;
    first_ = true;
    oneLine_.push_back(oneLine || (!oneLine_.empty() && oneLine_.back()));
    return *this;
  }
  JsonWriter& end(char c) {
    const bool oneLine = oneLine_.back();
    oneLine_.pop_back();
    if (!oneLine) newline();
    s_ += c;
    first_ = false;
    return *this;
  }
  void newline() {
    s_ += '\n';
    s_.append(2 * oneLine_.size(), ' ');
  }
  void item(const char* key) {
    if (!oneLine_.empty()) {
      if (!first_) s_ += oneLine_.back() ? ", " : ",";
      if (!oneLine_.back()) newline();
    }
    first_ = false;
    if (key != nullptr) {
      s_ += '"';
      s_ += key;
      s_ += "\": ";
    }
  }
  std::string s_;
  bool first_ = true;
  std::vector<bool> oneLine_;
};

}  // namespace imujoint::io
