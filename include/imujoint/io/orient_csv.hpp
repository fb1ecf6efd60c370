#pragma once
/// \file
/// CSV input/output of `imujoint orient` (design.md):
///  - input: a header naming at least `t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z`
///    (any order, other columns ignored; rad/s and m/s², physical sign);
///    lines starting with `#` (and blank lines) are comments; `nan`, `inf` or an
///    empty field parse as non-finite values (ErrorStateKalman skips such rows);
///  - output: `t_s,qw,qx,qy,qz,up_x,up_y,up_z`, one row per input row, written to
///    a temporary name and renamed at the end so a failure leaves no partial file.
/// The generic readCsvColumns() reads any named numeric columns the same way.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "imujoint/core/error.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint::io {

namespace detail {

inline std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

inline std::vector<std::string> splitComma(const std::string& line) {
  std::vector<std::string> fields;
  std::string::size_type start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    fields.push_back(trimmed(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

inline bool isComment(const std::string& line) {
  const std::string t = trimmed(line);
  return t.empty() || t[0] == '#';
}

/// One field as a double: a number, nan/inf (any case), or empty (= NaN).
inline bool parseField(const std::string& field, double& value) {
  if (field.empty()) {
    value = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  errno = 0;
  char* end = nullptr;
  value = std::strtod(field.c_str(), &end);
  return end == field.c_str() + field.size() && end != field.c_str();
}

}  // namespace detail

/// Reads the named columns of a CSV file into an N×k matrix (column j = names[j]).
/// Errors name the file, the line and what was expected.
inline Eigen::MatrixXd readCsvColumns(const std::string& path, const std::vector<std::string>& names) {
  std::ifstream in(path);
  IMUJOINT_CHECK(in.good(), path, ": cannot open for reading; expected a readable CSV file");
  std::string line;
  std::size_t lineNo = 0;
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++lineNo;
    if (detail::isComment(line)) continue;
    header = detail::splitComma(line);
    break;
  }
  std::string expected;
  for (std::size_t j = 0; j < names.size(); ++j) expected += (j ? "," : "") + names[j];
  IMUJOINT_CHECK(!header.empty(), path, ": no header line; expected a header naming ", expected);
  std::vector<std::size_t> index(names.size());
  for (std::size_t j = 0; j < names.size(); ++j) {
    std::size_t k = 0;
    while (k < header.size() && header[k] != names[j]) ++k;
    IMUJOINT_CHECK(k < header.size(), path, ":", lineNo, ": header has no column '", names[j],
                   "'; expected a header naming ", expected, " (any order)");
    index[j] = k;
  }
  std::vector<double> values;
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    if (detail::isComment(line)) continue;
    const std::vector<std::string> fields = detail::splitComma(line);
    IMUJOINT_CHECK(fields.size() == header.size(), path, ":", lineNo, ": ", fields.size(), " fields, expected ",
                   header.size(), " as in the header");
    for (std::size_t j = 0; j < names.size(); ++j) {
      double v = 0;
      IMUJOINT_CHECK(detail::parseField(fields[index[j]], v), path, ":", lineNo, ": column '", names[j],
                     "' = '", fields[index[j]], "'; expected a number (or nan)");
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
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  IMUJOINT_CHECK(f != nullptr, tmp, ": cannot open for writing; expected a writable path");
  bool ok = std::fputs("t_s,qw,qx,qy,qz,up_x,up_y,up_z\n", f) >= 0;
  for (Eigen::Index i = 0; ok && i < time.size(); ++i) {
    ok = std::fprintf(f, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", double(time(i)), double(quats(i, 0)),
                      double(quats(i, 1)), double(quats(i, 2)), double(quats(i, 3)), double(up(i, 0)),
                      double(up(i, 1)), double(up(i, 2))) > 0;
  }
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) std::remove(tmp.c_str());
  IMUJOINT_CHECK(ok, tmp, ": write failed; expected a writable path with free space");
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    IMUJOINT_CHECK(false, path, ": cannot rename ", tmp, " to it; expected a writable destination");
  }
}

}  // namespace imujoint::io
