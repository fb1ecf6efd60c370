#include <imujoint/io/orient_csv.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "support.hpp"

using namespace imujoint;

namespace {

/// A file in the temp directory, removed (with its .tmp sibling) at scope end.
struct TempFile {
  std::string path;
  explicit TempFile(const std::string& name, const std::string& content = {})
      : path((std::filesystem::temp_directory_path() / ("imujoint_test_orient_csv_" + name)).string()) {
    if (!content.empty()) {
      std::ofstream out(path);
      out << content;
    }
  }
  ~TempFile() {
    std::remove(path.c_str());
    std::remove((path + ".tmp").c_str());
  }
};

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("orient CSV: columns in any order among others, comments, nan and empty fields") {
  const TempFile f("order.csv",
                   "# a comment line\n"
                   "acc_z,extra,t_s,gyr_z,gyr_y,gyr_x,acc_y,acc_x\n"
                   "9.81,foo_is_ignored?,0.0,0.3,0.2,0.1,0.5,0.4\n"
                   "\n"
                   "# another comment\n"
                   "nan,1,0.01,-0.3,-0.2,-0.1,,0.4\n");
  // The "extra" column holds text: only named columns are parsed.
  const io::OrientInput in = io::readOrientCsv(f.path);
  REQUIRE(in.time.size() == 2);
  CHECK(in.time(1) == 0.01);
  CHECK(in.gyro.row(0) == Eigen::RowVector3d(0.1, 0.2, 0.3));
  CHECK(in.acc(0, 0) == 0.4);
  CHECK(in.acc(0, 1) == 0.5);
  CHECK(in.acc(0, 2) == 9.81);
  CHECK(std::isnan(in.acc(1, 2)));  // nan
  CHECK(std::isnan(in.acc(1, 1)));  // empty field
  CHECK(in.gyro(1, 0) == -0.1);
}

TEST_CASE("orient CSV: the shipped BROAD slice reads as it is") {
  const io::OrientInput in =
      io::readOrientCsv(std::string(IMUJOINT_TEST_DATA_DIR) + "/broad_16_fast_translation_slice.csv");
  CHECK(in.time.size() == 20000);
  // At rest at the start: the accelerometer reads about +9.81 m/s² in magnitude.
  CHECK(in.acc.row(0).norm() == doctest::Approx(9.81).epsilon(0.02));
}

TEST_CASE("orient CSV: writer writes the documented header, one row per sample, and no temp file") {
  const TempFile f("out.csv");
  Series<double> t(2);
  t << 0.0, 0.5;
  Eigen::Matrix<double, 2, 4> q;
  q << 1, 0, 0, 0, 0.5, 0.5, 0.5, 0.5;
  Eigen::Matrix<double, 2, 3> up;
  up << 0, 0, 1, 0, 1, 0;
  io::writeOrientCsv(f.path, t, q, up);
  // No temporary sibling ("out.csv.tmp-…") is left behind.
  const std::filesystem::path written(f.path);
  for (const auto& e : std::filesystem::directory_iterator(written.parent_path()))
    CHECK(e.path().filename().string().rfind(written.filename().string() + ".tmp", 0) == std::string::npos);
  const Eigen::MatrixXd back = io::readCsvColumns(f.path, {"t_s", "qw", "qx", "qy", "qz", "up_x", "up_y", "up_z"});
  REQUIRE(back.rows() == 2);
  CHECK(back(1, 0) == 0.5);
  CHECK(back.row(1).segment<4>(1) == Eigen::RowVector4d(0.5, 0.5, 0.5, 0.5));
  CHECK(back.row(1).tail<3>() == Eigen::RowVector3d(0, 1, 0));
  CHECK(slurp(f.path).rfind("t_s,qw,qx,qy,qz,up_x,up_y,up_z\n", 0) == 0);
}

TEST_CASE("orient CSV error: missing file") {
  CHECK_THROWS_WITH_AS(io::readOrientCsv("/nonexistent/dir/file.csv"),
                       doctest::Contains("/nonexistent/dir/file.csv: cannot open for reading"), Error);
}

TEST_CASE("orient CSV error: header without a required column names file, line and the expected columns") {
  const TempFile f("nocol.csv", "# c\nt_s,gyr_x,gyr_y,acc_x,acc_y,acc_z\n0,0,0,0,0,9.81\n");
  CHECK_THROWS_WITH_AS(io::readOrientCsv(f.path),
                       doctest::Contains("nocol.csv:2: header has no column 'gyr_z'; expected a header naming "
                                         "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z"),
                       Error);
}

TEST_CASE("orient CSV error: a field that is not a number") {
  const TempFile f("badnum.csv", "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,9.81\n0.01,0,abc,0,0,0,9.81\n");
  CHECK_THROWS_WITH_AS(io::readOrientCsv(f.path),
                       doctest::Contains("badnum.csv:3: column 'gyr_y' = 'abc'; expected a number (or nan)"), Error);
}

TEST_CASE("orient CSV error: a line with the wrong number of fields") {
  const TempFile f("fields.csv", "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,9.81\n");
  CHECK_THROWS_WITH_AS(io::readOrientCsv(f.path), doctest::Contains("fields.csv:2: 6 fields, expected 7"), Error);
}

TEST_CASE("orient CSV error: no data rows, or no header") {
  const TempFile empty("empty.csv", "# only a comment\n");
  CHECK_THROWS_WITH_AS(io::readOrientCsv(empty.path), doctest::Contains("no header line"), Error);
  const TempFile headerOnly("header.csv", "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n");
  CHECK_THROWS_WITH_AS(io::readOrientCsv(headerOnly.path), doctest::Contains("no data rows"), Error);
}

TEST_CASE("orient CSV error: writer with mismatched sizes writes nothing") {
  const TempFile f("mismatch.csv");
  CHECK_THROWS_WITH_AS(io::writeOrientCsv(f.path, Series<double>::Zero(3), Eigen::MatrixXd::Zero(2, 4),
                                          Eigen::MatrixXd::Zero(3, 3)),
                       doctest::Contains("3 times, 2 quaternions, 3 up rows"), Error);
  CHECK(!std::filesystem::exists(f.path));
  CHECK_THROWS_WITH_AS(io::writeOrientCsv("/nonexistent/dir/out.csv", Series<double>::Zero(1),
                                          Eigen::MatrixXd::Zero(1, 4), Eigen::MatrixXd::Zero(1, 3)),
                       doctest::Contains("cannot open for writing"), Error);
}

TEST_CASE("orient CSV error: time that goes backwards or is not finite names the file line") {
  const TempFile back("back.csv",
                      "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0.02,0,0,0,0,0,9.81\n0.01,0,0,0,0,0,9.81\n");
  CHECK_THROWS_WITH_AS(io::readOrientCsv(back.path),
                       doctest::Contains("back.csv:3: t_s = 0.01 after 0.02"), Error);
  const TempFile nanTime("nantime.csv", "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\nnan,0,0,0,0,0,9.81\n");
  CHECK_THROWS_WITH_AS(io::readOrientCsv(nanTime.path),
                       doctest::Contains("expected finite, strictly increasing times"), Error);
}
