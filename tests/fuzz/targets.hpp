#pragma once
/// \file
/// The fuzz targets of the io/ readers (issue 8), one function per reader, shared by
/// the libFuzzer programs (tests/fuzz/fuzz_<target>.cpp, clang) and by the corpus
/// replay test (tests/test_fuzz_corpus.cpp, every build incl. the sanitizer preset).
/// Each parses arbitrary bytes; imujoint::Error is the only allowed failure. What a
/// reader accepts must go through the matching writer and read back to the same
/// shape and values (to the writer's resolution); a broken invariant throws
/// std::logic_error, which the fuzzer reports as a crash.
/// To add a reader: a function here, a fuzz_<name>.cpp, a corpus/<name>/ directory.
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include <imujoint/io/metabase_csv.hpp>
#include <imujoint/io/orient_csv.hpp>
#include <imujoint/io/reference_csv.hpp>
#include <imujoint/signal/sample_rate.hpp>

namespace imujoint::fuzz {

inline void require(bool ok, const char* what) {
  if (!ok) throw std::logic_error(std::string("fuzz invariant broken: ") + what);
}

/// a and b agree: both non-finite, or |a - b| <= tolerance.
inline bool same(double a, double b, double tolerance) {
  return std::isfinite(a) ? std::isfinite(b) && std::abs(a - b) <= tolerance : !std::isfinite(b);
}

/// The spacing of doubles at v (what a fixed-decimal text cannot resolve above 2^53).
inline double spacing(double v) { return std::nextafter(std::abs(v), HUGE_VAL) - std::abs(v); }

inline void metabase(std::string_view text) {
  io::MetabaseStream s;
  try {
    s = io::parseMetabaseCsv(text, "fuzz.csv");
  } catch (const Error&) {
    return;
  }
  require(s.size() >= 1 && static_cast<std::size_t>(s.values.rows()) == s.size(), "metabase: rows");
  const io::MetabaseStream back = io::parseMetabaseCsv(io::metabaseCsvText(s), "roundtrip.csv");
  require(back.size() == s.size() && back.epochMs == s.epochMs && back.quantity == s.quantity &&
              back.utcOffsetMinutes == s.utcOffsetMinutes,
          "metabase: round trip shape");
  for (Eigen::Index k = 0; k < s.values.rows(); ++k)
    for (int i = 0; i < 3; ++i)
      require(same(back.values(k, i), s.values(k, i), 5.0001e-4 + spacing(s.values(k, i))), "metabase: values");
}

inline void reference(std::string_view text) {
  io::ReferenceTable t;
  try {
    t = io::parseReferenceCsv(text, "fuzz.csv");
  } catch (const Error&) {
    return;
  }
  std::string written;
  try {
    written = io::referenceCsvText(t);
  } catch (const Error&) {
    return;  // times closer than the writer's 1e-6 s resolution: refused, documented
  }
  const io::ReferenceTable back = io::parseReferenceCsv(written, "roundtrip.csv");
  require(back.size() == t.size(), "reference: round trip rows");
  for (std::size_t k = 0; k < t.size(); ++k) {
    require(same(back.time[k], t.time[k], 5.0001e-7 + spacing(t.time[k])), "reference: time");
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        require(same(back.thigh[k](r, c), t.thigh[k](r, c), 5.0001e-10 + spacing(t.thigh[k](r, c))), "thigh");
        require(same(back.shank[k](r, c), t.shank[k](r, c), 5.0001e-10 + spacing(t.shank[k](r, c))), "shank");
      }
    for (int i = 0; i < 3; ++i) {
      const auto row = static_cast<Eigen::Index>(k);
      require(same(back.pedal(row, i), t.pedal(row, i), 5.0001e-7 + spacing(t.pedal(row, i))), "pedal");
    }
  }
}

inline void orient(std::string_view text) {
  io::OrientInput in;
  try {
    in = io::parseOrientCsv(text, "fuzz.csv");
  } catch (const Error&) {
    return;
  }
  const Eigen::Index n = in.time.size();
  require(n >= 1 && in.gyro.rows() == n && in.acc.rows() == n, "orient: rows");
  for (Eigen::Index i = 1; i < n; ++i) require(in.time(i) > in.time(i - 1), "orient: increasing time");
  try {
    medianSampleRate(in.time, "fuzz.csv");
  } catch (const Error&) {
  }
  // The writer takes any values (here the input's own columns as "quaternions" and "up").
  Eigen::MatrixXd q(n, 4);
  q << in.gyro, in.acc.col(0);
  const std::string written = io::orientCsvText(in.time, q, in.acc);
  const io::CsvColumns back =
      io::parseCsvColumns(written, "roundtrip.csv", {"t_s", "qw", "qx", "qy", "qz", "up_x", "up_y", "up_z"});
  require(back.values.rows() == n, "orient: round trip rows");
  for (Eigen::Index i = 0; i < n; ++i) {
    require(same(back.values(i, 0), in.time(i), 5.0001e-7 + spacing(in.time(i))), "orient: time");
    for (int j = 0; j < 4; ++j)
      require(same(back.values(i, 1 + j), q(i, j), 5e-9 * std::abs(q(i, j)) + 1e-300), "orient: quaternion");
    for (int j = 0; j < 3; ++j)
      require(same(back.values(i, 5 + j), in.acc(i, j), 5e-9 * std::abs(in.acc(i, j)) + 1e-300), "orient: up");
  }
}

}  // namespace imujoint::fuzz
