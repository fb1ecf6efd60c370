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

/// Writes reference.csv (time 6 decimals, matrix entries 9, pedal 6; `nan` for occluded),
/// through a temporary file and a rename. Throws imujoint::Error for mismatched sizes or
/// times that are not finite and strictly increasing, before anything is written.
inline void writeReferenceCsv(const std::filesystem::path& path, const ReferenceTable& t) {
  const std::size_t n = t.time.size();
  IMUJOINT_CHECK(t.thigh.size() == n && t.shank.size() == n && static_cast<std::size_t>(t.pedal.rows()) == n,
                 path.string(), ": ", n, " times but ", t.thigh.size(), " thigh, ", t.shank.size(), " shank and ",
                 t.pedal.rows(), " pedal rows; expected one of each per frame");
  for (std::size_t k = 0; k < n; ++k)
    IMUJOINT_CHECK(std::isfinite(t.time[k]) && (k == 0 || t.time[k] > t.time[k - 1]), path.string(),
                   ": time ", t.time[k], " at frame ", k, "; expected finite, strictly increasing times");
  std::string out;
  out.reserve(256 + n * 240);
  out += referenceHeader();
  out += '\n';
  for (std::size_t k = 0; k < n; ++k) {
    csvtext::appendFixed(out, t.time[k], 6);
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
  csvtext::writeFileAtomically(path, out);
}

/// Reads reference.csv; the header must name the 22 columns in order. Errors name the file and line.
inline ReferenceTable readReferenceCsv(const std::filesystem::path& path) {
  const std::string name = path.string();
  const std::string text = csvtext::readFile(path);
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
    IMUJOINT_CHECK(csvtext::trim(f[i]) == expected[i], name, " line 1, column ", i + 1, ": '", std::string(f[i]),
                   "', expected '", std::string(expected[i]), "'");
  ReferenceTable t;
  std::vector<double> pedal;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto value = [&](std::string_view field, std::size_t no, std::size_t col) {
    const std::string_view s = csvtext::trim(field);
    if (s.empty() || s == "nan" || s == "NaN" || s == "NAN") return nan;
    double v = 0.0;
    IMUJOINT_CHECK(csvtext::parseDouble(s, v), name, " line ", no, ", field ", col + 1, " (", std::string(expected[col]),
                   "): '", std::string(field), "' is not a number");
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
                   time, "; expected finite and greater than the previous line's");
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

}  // namespace imujoint::io
