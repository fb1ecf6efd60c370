#pragma once
/// \file
/// Text helpers shared by the MetaBase, reference and orient CSV readers/writers
/// (namespace io::csvtext, internal): locale-independent number formatting and
/// parsing, field splitting, and the write-to-temporary-then-rename file output.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <random>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "imujoint/core/error.hpp"

namespace imujoint::io::csvtext {

/// Appends an integer.
inline void appendInt(std::string& out, std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

/// Appends v with exactly `decimals` digits after the point ("nan" if not finite).
/// Rounds v·10^decimals to an integer (IEEE arithmetic, so the text is the same on
/// every platform) and never writes "-0.000".
inline void appendFixed(std::string& out, double v, int decimals) {
  if (!std::isfinite(v)) {
    out += "nan";
    return;
  }
  IMUJOINT_ASSERT(decimals >= 0 && decimals <= 12);
  static const double kPow10[] = {1, 10, 100, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12};
  const double scaled = std::round(v * kPow10[decimals]);
  if (std::abs(scaled) < 9e18) {
    auto m = static_cast<std::int64_t>(scaled);
    if (m < 0) {
      out += '-';
      m = -m;
    }
    const auto p = static_cast<std::int64_t>(kPow10[decimals]);
    appendInt(out, m / p);
    if (decimals > 0) {
      out += '.';
      char digits[16];
      std::int64_t frac = m % p;
      for (int i = decimals - 1; i >= 0; --i) {
        digits[i] = static_cast<char>('0' + frac % 10);
        frac /= 10;
      }
      out.append(digits, static_cast<std::size_t>(decimals));
    }
    return;
  }
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  out.append(buf, r.ptr);
}

/// Appends the shortest text that reads back to exactly v (JSON-safe: "null" if not finite).
inline void appendShortest(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

/// Splits a line at commas (no quoting: MetaBase and reference files never quote).
inline void splitFields(std::string_view line, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
}

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

/// Parses a whole field as a double (locale-independent); accepts a leading '+'.
inline bool parseDouble(std::string_view s, double& v) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

/// Parses a whole field as an integer.
inline bool parseInt(std::string_view s, std::int64_t& v) {
  s = trim(s);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

/// The whole file as a string; throws imujoint::Error naming the file if it cannot be read.
inline std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  IMUJOINT_CHECK(in.good(), path.string(), ": cannot open for reading; expected a readable file");
  std::ostringstream s;
  s << in.rdbuf();
  IMUJOINT_CHECK(!in.bad(), path.string(), ": read error");
  return s.str();
}

/// Writes `content` to `path` through a temporary file in the same directory and a
/// rename, so a failure never leaves a partial file under the final name.
inline void writeFileAtomically(const std::filesystem::path& path, const std::string& content) {
  std::filesystem::path tmp = path;
  // A name of our own beside the target (same file system, so the rename is
  // atomic), unique so that two writers never share it and a user's own
  // "name.tmp" is never overwritten.
  tmp += ".tmp-" + std::to_string(std::random_device{}());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    IMUJOINT_CHECK(out.good(), path.string(), ": cannot open for writing (through ", tmp.string(),
                   "); expected a writable path");
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.close();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      imujoint::detail::fail(path.string(), ": write error (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    imujoint::detail::fail(path.string(), ": cannot rename the temporary file into place");
  }
}

/// Iterates over the lines of a text (LF or CRLF), giving 1-based line numbers.
class LineReader {
public:
  explicit LineReader(std::string_view text) : text_(text) {
    if (text_.size() >= 3 && text_.substr(0, 3) == "\xEF\xBB\xBF") text_.remove_prefix(3);  // UTF-8 BOM
  }
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t end = text_.find('\n', pos_);
    line = text_.substr(pos_, end == std::string_view::npos ? std::string_view::npos : end - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end == std::string_view::npos ? text_.size() : end + 1;
    ++number_;
    return true;
  }
  std::size_t number() const { return number_; }

private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

}  // namespace imujoint::io::csvtext
