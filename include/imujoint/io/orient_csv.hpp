#pragma once
/// \file
/// CSV input/output of `imujoint orient` (docs/file-formats.md):
///  - input: a header naming at least `t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z`
///    (any order, other columns ignored; rad/s and m/s², physical sign);
///    lines starting with `#` (and blank lines) are comments; `nan`, `inf` or an
///    empty field parse as non-finite values (ErrorStateKalman skips such rows);
///  - output: `t_s,qw,qx,qy,qz,up_x,up_y,up_z`, one row per input row, written to
///    a temporary name and renamed at the end so a failure leaves no partial file.
/// The generic readCsvColumns() reads any named numeric columns the same way.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "imujoint/core/error.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/io/csv_text.hpp"

namespace imujoint::io {

namespace csvtext {

inline bool isComment(std::string_view line) {
  const std::string_view t = csvtext::trim(line);
  return t.empty() || t.front() == '#';
}

/// One field as a double: a number, nan/inf (any case), or empty (= NaN).
inline bool parseField(std::string_view field, double& value) {
  if (csvtext::trim(field).empty()) {
    value = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  return csvtext::parseDouble(field, value);
}

}  // namespace csvtext

/// Reads the named columns of a CSV file into an N×k matrix (column j = names[j]).
/// Errors name the file, the line and what was expected.
inline Eigen::MatrixXd readCsvColumns(const std::string& path, const std::vector<std::string>& names) {
  const std::string text = csvtext::readFile(path);
  csvtext::LineReader lines(text);
  std::string_view line;
  std::vector<std::string_view> header;
  while (lines.next(line)) {
    if (csvtext::isComment(line)) continue;
    csvtext::splitFields(line, header);
    for (auto& h : header) h = csvtext::trim(h);
    break;
  }
  std::string expected;
  for (std::size_t j = 0; j < names.size(); ++j) expected += (j ? "," : "") + names[j];
  IMUJOINT_CHECK(!header.empty(), path, ": no header line; expected a header naming ", expected);
  std::vector<std::size_t> index(names.size());
  for (std::size_t j = 0; j < names.size(); ++j) {
    std::size_t k = 0;
    while (k < header.size() && header[k] != names[j]) ++k;
    IMUJOINT_CHECK(k < header.size(), path, ":", lines.number(), ": header has no column '", names[j],
                   "'; expected a header naming ", expected, " (any order)");
    index[j] = k;
  }
  std::vector<double> values;
  std::vector<std::string_view> fields;
  std::size_t rows = 0;
  while (lines.next(line)) {
    if (csvtext::isComment(line)) continue;
    csvtext::splitFields(line, fields);
    IMUJOINT_CHECK(fields.size() == header.size(), path, ":", lines.number(), ": ", fields.size(),
                   " fields, expected ", header.size(), " as in the header");
    for (std::size_t j = 0; j < names.size(); ++j) {
      double v = 0;
      IMUJOINT_CHECK(csvtext::parseField(fields[index[j]], v), path, ":", lines.number(), ": column '", names[j],
                     "' = '", csvtext::trim(fields[index[j]]), "'; expected a number (or nan)");
      values.push_back(v);
    }
    ++rows;
  }
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(names.size()));
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t j = 0; j < names.size(); ++j)
      out(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(j)) = values[r * names.size() + j];
  return out;
}

/// The input of `imujoint orient`.
struct OrientInput {
  Series<double> time;     ///< t_s, seconds
  Samples3<double> gyro;   ///< rad/s, body frame
  Samples3<double> acc;    ///< m/s², physical sign
};

/// Reads t_s, gyr_*, acc_* (non-finite values kept; see the file comment).
inline OrientInput readOrientCsv(const std::string& path) {
  const Eigen::MatrixXd m =
      readCsvColumns(path, {"t_s", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"});
  IMUJOINT_CHECK(m.rows() >= 1, path, ": no data rows; expected at least one sample after the header");
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    IMUJOINT_CHECK(std::isfinite(m(i, 0)) && (i == 0 || m(i, 0) > m(i - 1, 0)), path, ": data row ", i + 1,
                   ": t_s = ", m(i, 0), i > 0 ? " after " : "", i > 0 ? std::to_string(m(i - 1, 0)) : std::string(),
                   "; expected finite, strictly increasing times");
  OrientInput in;
  in.time = m.col(0);
  in.gyro = m.middleCols(1, 3);
  in.acc = m.middleCols(4, 3);
  return in;
}

/// Writes `t_s,qw,qx,qy,qz,up_x,up_y,up_z`: time (N), quaternions (N×4, w x y z,
/// body -> global z up), up (N×3, body frame). Temp file + rename.
template <class DT, class DQ, class DU>
void writeOrientCsv(const std::string& path, const Eigen::MatrixBase<DT>& time, const Eigen::MatrixBase<DQ>& quats,
                    const Eigen::MatrixBase<DU>& up) {
  IMUJOINT_CHECK(quats.cols() == 4 && up.cols() == 3, "writeOrientCsv: quaternions have ", quats.cols(),
                 " columns and up ", up.cols(), "; expected 4 and 3");
  IMUJOINT_CHECK(quats.rows() == time.size() && up.rows() == time.size(), "writeOrientCsv: ", time.size(),
                 " times, ", quats.rows(), " quaternions, ", up.rows(), " up rows; expected the same number");
  std::string out = "t_s,qw,qx,qy,qz,up_x,up_y,up_z\n";
  char row[256];
  for (Eigen::Index i = 0; i < time.size(); ++i) {
    const int n = std::snprintf(row, sizeof row, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", double(time(i)),
                                double(quats(i, 0)), double(quats(i, 1)), double(quats(i, 2)), double(quats(i, 3)),
                                double(up(i, 0)), double(up(i, 1)), double(up(i, 2)));
    IMUJOINT_ASSERT(n > 0 && n < int(sizeof row));
    out.append(row, static_cast<std::size_t>(n));
  }
  csvtext::writeFileAtomically(path, out);
}

}  // namespace imujoint::io
