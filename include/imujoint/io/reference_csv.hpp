#pragma once
/// \file
/// `reference.csv` of a session directory (docs/file-formats.md): optical rigid-body rotation
/// matrices (body → lab, row-major) of thigh and shank and the pedal marker (m, lab
/// x forward, z up, crank axis along y), one row per optical frame:
///
///     time_s,thigh_r11,...,thigh_r33,shank_r11,...,shank_r33,pedal_x,pedal_y,pedal_z
///
/// `nan` or an empty field = occluded. time_s is the optical clock (s), strictly increasing.
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "imujoint/core/error.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/io/csv_text.hpp"

namespace imujoint::io {

/// The contents of reference.csv. Occluded entries are NaN.
struct ReferenceTable {
  std::vector<double> time;          ///< [s] optical clock
  std::vector<Mat3<double>> thigh;   ///< rigid-body rotation, body → lab
  std::vector<Mat3<double>> shank;
  Samples3<double> pedal;            ///< [m] lab

  std::size_t size() const { return time.size(); }
};

/// The header line of reference.csv (without newline), 22 columns.
inline std::string referenceHeader() {
  std::string h = "time_s";
  for (const char* body : {"thigh", "shank"})
    for (int r = 1; r <= 3; ++r)
      for (int c = 1; c <= 3; ++c) h += std::string(",") + body + "_r" + char('0' + r) + char('0' + c);
  h += ",pedal_x,pedal_y,pedal_z";
  return h;
}

/// The text of reference.csv (time 6 decimals, matrix entries 9, pedal 6; `nan` for
/// occluded). Throws imujoint::Error for mismatched sizes or times that are not finite
/// and strictly increasing once written (so readReferenceCsv() reads back every table
/// this writes); `name` goes into the errors.
inline std::string referenceCsvText(const ReferenceTable& t, const std::string& name = "reference table") {
  const std::string file = csvtext::printable(name);
  const std::size_t n = t.time.size();
  IMUJOINT_CHECK(t.thigh.size() == n && t.shank.size() == n && static_cast<std::size_t>(t.pedal.rows()) == n,
                 file, ": ", n, " times but ", t.thigh.size(), " thigh, ", t.shank.size(), " shank and ",
                 t.pedal.rows(), " pedal rows; expected one of each per frame");
  for (std::size_t k = 0; k < n; ++k)
    IMUJOINT_CHECK(std::isfinite(t.time[k]) && (k == 0 || t.time[k] > t.time[k - 1]), file,
                   ": time ", csvtext::numberText(t.time[k]), " at frame ", k, "; expected finite, strictly increasing times");
  std::string out;
  out.reserve(256 + n * 240);
  out += referenceHeader();
  out += '\n';
  double previous = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t at = out.size();
    csvtext::appendFixed(out, t.time[k], 6);
    // The reader needs strictly increasing times as written (6 decimals), not only as given.
    double written = 0.0;
    csvtext::parseDouble(std::string_view(out).substr(at), written);
    IMUJOINT_CHECK(k == 0 || written > previous, file, ": time ", csvtext::numberText(t.time[k]), " at frame ", k,
                   " is written as ", out.substr(at), ", not after the previous frame's; expected times at least "
                   "1e-6 s apart");
    previous = written;
    for (const Mat3<double>* m : {&t.thigh[k], &t.shank[k]})
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
          out += ',';
          csvtext::appendFixed(out, (*m)(r, c), 9);
        }
    for (int i = 0; i < 3; ++i) {
      out += ',';
      csvtext::appendFixed(out, t.pedal(static_cast<Eigen::Index>(k), i), 6);
    }
    out += '\n';
  }
  return out;
}

/// Writes referenceCsvText() to `path` through a temporary file and a rename; nothing
/// is written when the table is refused.
inline void writeReferenceCsv(const std::filesystem::path& path, const ReferenceTable& t) {
  csvtext::writeFileAtomically(path, referenceCsvText(t, path.string()));
}

/// Parses the text of reference.csv; the header must name the 22 columns in order.
/// Errors name `file`, the line and the column, with the offending field escaped.
inline ReferenceTable parseReferenceCsv(std::string_view text, const std::string& file) {
  const std::string name = csvtext::printable(file);
  csvtext::LineReader lines(text);
  std::string_view line;
  IMUJOINT_CHECK(lines.next(line), name, " line 1: empty file; expected the reference.csv header");
  std::vector<std::string_view> f;
  csvtext::splitFields(line, f);
  std::vector<std::string_view> expected;
  const std::string header = referenceHeader();
  csvtext::splitFields(header, expected);
  IMUJOINT_CHECK(f.size() == expected.size(), name, " line 1: header has ", f.size(), " fields, expected ",
                 expected.size(), " (", header, ")");
  for (std::size_t i = 0; i < f.size(); ++i)
    IMUJOINT_CHECK(csvtext::trim(f[i]) == expected[i], name, " line 1, column ", i + 1, ": '", csvtext::printable(f[i]),
                   "', expected '", std::string(expected[i]), "'");
  ReferenceTable t;
  std::vector<double> pedal;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto value = [&](std::string_view field, std::size_t no, std::size_t col) {
    const std::string_view s = csvtext::trim(field);
    if (s.empty() || s == "nan" || s == "NaN" || s == "NAN") return nan;
    double v = 0.0;
    IMUJOINT_CHECK(csvtext::parseDouble(s, v), name, " line ", no, ", field ", col + 1, " (", std::string(expected[col]),
                   "): '", csvtext::printable(field), "' is not a number");
    return v;
  };
  while (lines.next(line)) {
    if (csvtext::trim(line).empty()) continue;
    const std::size_t no = lines.number();
    csvtext::splitFields(line, f);
    IMUJOINT_CHECK(f.size() == expected.size(), name, " line ", no, ": expected ", expected.size(),
                   " comma-separated fields, got ", f.size());
    const double time = value(f[0], no, 0);
    IMUJOINT_CHECK(std::isfinite(time) && (t.time.empty() || time > t.time.back()), name, " line ", no, ": time_s ",
                   csvtext::numberText(time), t.time.empty() ? "" : " after ",
                   t.time.empty() ? std::string() : csvtext::numberText(t.time.back()), "; expected finite and greater than the previous line's");
    t.time.push_back(time);
    Mat3<double> th, sh;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        th(r, c) = value(f[static_cast<std::size_t>(1 + 3 * r + c)], no, static_cast<std::size_t>(1 + 3 * r + c));
        sh(r, c) = value(f[static_cast<std::size_t>(10 + 3 * r + c)], no, static_cast<std::size_t>(10 + 3 * r + c));
      }
    t.thigh.push_back(th);
    t.shank.push_back(sh);
    for (std::size_t i = 19; i < 22; ++i) pedal.push_back(value(f[i], no, i));
  }
  IMUJOINT_CHECK(!t.time.empty(), name, ": no data rows after the header; expected at least one frame");
  t.pedal = Eigen::Map<const Samples3<double>>(pedal.data(), static_cast<Eigen::Index>(t.time.size()), 3);
  return t;
}

/// Reads reference.csv (parseReferenceCsv() on the file's text).
inline ReferenceTable readReferenceCsv(const std::filesystem::path& path) {
  return parseReferenceCsv(csvtext::readFile(path), path.string());
}

}  // namespace imujoint::io
