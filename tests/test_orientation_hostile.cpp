// Hostile samples for every orientation filter (issue 8, defects 3 and 4): a
// sample beyond the physical limits (orientation_batch.hpp) is skipped and counted
// exactly like a non-finite one, and every output row is a unit quaternion with a
// unit up axis, or explicitly invalid (before the filter could start).
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <imujoint/orientation.hpp>

#include "support.hpp"

using namespace imujoint;

namespace {

constexpr double kRate = 100.0;

/// A recording: 2 s at rest (tilted), then a turn at 1.5 rad/s about a fixed body
/// axis. The accelerometer is gravity in the body frame, turned with the body.
struct Recording {
  Samples3<double> gyro, acc;
};

Recording recording(Eigen::Index n = 500) {
  Recording r;
  r.gyro.setZero(n, 3);
  r.acc.resize(n, 3);
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  Eigen::Quaterniond q(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()));  // body -> global
  for (Eigen::Index i = 0; i < n; ++i) {
    const double rate = i >= 200 ? 1.5 : 0.0;
    r.gyro.row(i) = (rate * axis).transpose();
    r.acc.row(i) = (q.conjugate() * Eigen::Vector3d(0, 0, kGravity)).transpose();
    q = q * Eigen::Quaterniond(Eigen::AngleAxisd(rate / kRate, axis));
  }
  return r;
}

/// One filter of each kind behind one signature: the batch result and the skip count.
template <class S>
struct Runner {
  std::string name;
  std::function<std::pair<OrientationBatch<S>, std::uint64_t>(const Samples3<double>&, const Samples3<double>&)> run;
};

template <class S>
std::vector<Runner<S>> runners() {
  const S ts = S(1) / S(kRate);
  // A fresh filter for every run, made by `make`.
  auto of = [](auto make) {
    return [make](const Samples3<double>& g, const Samples3<double>& a) {
      auto filter = make();
      auto out = filter.batch(g, a);
      return std::make_pair(std::move(out), static_cast<std::uint64_t>(filter.skippedSamples()));
    };
  };
  typename ErrorStateKalman<S>::Params imufilterMode;
  imufilterMode.mode = EskfMode::Imufilter;
  return {{"RobustEskf", of([ts] { return RobustEskf<S>(typename RobustEskf<S>::Params{}, ts); })},
          {"ImufilterEskf", of([ts] { return ImufilterEskf<S>(typename ImufilterEskf<S>::Params{}, ts); })},
          {"SoraIntegrator", of([ts] { return SoraIntegrator<S>(ts); })},
          {"ErrorStateKalman robust",
           of([ts] { return ErrorStateKalman<S>(typename ErrorStateKalman<S>::Params{}, ts); })},
          {"ErrorStateKalman imufilter", of([ts, imufilterMode] { return ErrorStateKalman<S>(imufilterMode, ts); })}};
}

/// Every valid row: finite, unit quaternion, unit up; invalid rows are all NaN.
template <class S>
void checkRows(const OrientationBatch<S>& b, double tolerance) {
  for (Eigen::Index i = 0; i < b.size(); ++i) {
    if (!b.valid(i)) {
      CHECK(b.quaternions.row(i).array().isNaN().all());
      CHECK(b.up.row(i).array().isNaN().all());
      continue;
    }
    INFO("row ", i);
    REQUIRE(b.quaternions.row(i).allFinite());
    REQUIRE(b.up.row(i).allFinite());
    CHECK(std::abs(double(b.quaternions.row(i).norm()) - 1.0) <= tolerance);
    CHECK(std::abs(double(b.up.row(i).norm()) - 1.0) <= tolerance);
  }
}

}  // namespace

TEST_CASE_TEMPLATE("a sample beyond the physical limits is skipped and counted like a NaN (defect 3)", S, float,
                   double) {
  const Recording clean = recording();
  const double big = 1e160;
  struct Bad {
    const char* what;
    bool gyro;
    int axis;
    double value;
  };
  // 1e160 and the first values past each limit, on the gyro and on the accelerometer.
  const double gyroPast = std::nextafter(kMaxGyroRadPerSec, 1e300) * 1.0000001;
  const double accPast = std::nextafter(kMaxAccMetresPerSec2, 1e300) * 1.0000001;
  for (const Bad bad : {Bad{"gyro 1e160", true, 0, big}, Bad{"gyro -1e160", true, 2, -big},
                        Bad{"acc 1e160", false, 2, big}, Bad{"acc -1e160", false, 1, -big},
                        Bad{"gyro just past the limit", true, 1, gyroPast},
                        Bad{"acc just past the limit", false, 0, -accPast}}) {
    for (const Eigen::Index at : {Eigen::Index(0), Eigen::Index(100), Eigen::Index(300)}) {
      Recording corrupt = clean, withNan = clean;
      (bad.gyro ? corrupt.gyro : corrupt.acc)(at, bad.axis) = bad.value;
      (bad.gyro ? withNan.gyro : withNan.acc)(at, bad.axis) = std::numeric_limits<double>::quiet_NaN();
      for (auto& r : runners<S>()) {
        INFO(r.name, ", ", std::string(bad.what), " at sample ", at);
        const auto [out, skipped] = r.run(corrupt.gyro, corrupt.acc);
        const auto [reference, skippedNan] = r.run(withNan.gyro, withNan.acc);
        // SORA starts from the first accelerometer sample alone and ignores the accelerometer
        // after: a bad gyro at the start or a bad acc later is not used, so not skipped.
        const bool ignored = r.name == "SoraIntegrator" && (bad.gyro ? at == 0 : at > 0);
        CHECK(skipped == (ignored ? 0u : 1u));
        CHECK(skipped == skippedNan);
        // Exactly what a NaN in its place gives: rows equal (NaN rows equal as NaN).
        for (Eigen::Index i = 0; i < out.size(); ++i) {
          REQUIRE(out.valid(i) == reference.valid(i));
          if (out.valid(i)) REQUIRE(out.quaternions.row(i) == reference.quaternions.row(i));
        }
        CHECK(out.validCount() == out.size() - (at == 0 && !ignored ? 1 : 0));
        checkRows(out, test::tol<S>(1e-9, 1e-5));
      }
    }
  }
}

TEST_CASE_TEMPLATE("samples at the physical limits are used and the output stays unit length (defect 3)", S, float,
                   double) {
  Recording r = recording();
  // One sample at the gyro limit on every axis, a run at the accelerometer limit, sign flips.
  r.gyro.row(250).setConstant(kMaxGyroRadPerSec);
  for (Eigen::Index i = 300; i < 305; ++i) r.acc.row(i) << kMaxAccMetresPerSec2, -kMaxAccMetresPerSec2, 0.0;
  r.gyro.row(350) << -kMaxGyroRadPerSec, kMaxGyroRadPerSec, -kMaxGyroRadPerSec;
  r.acc.row(351).setZero();  // a zero accelerometer after the start: a free fall, usable
  r.acc.row(352) << 1e-300, 0.0, 0.0;
  for (auto& run : runners<S>()) {
    INFO(run.name);
    const auto [out, skipped] = run.run(r.gyro, r.acc);
    CHECK(skipped == 0u);
    CHECK(out.validCount() == out.size());
    checkRows(out, test::tol<S>(1e-9, 1e-5));
  }
}

TEST_CASE_TEMPLATE("a filter that never starts gives only invalid rows (all-NaN or all-zero acc; defect 4)", S, float,
                   double) {
  const Recording clean = recording(50);
  for (const double fill : {std::numeric_limits<double>::quiet_NaN(), 0.0, 1e160}) {
    Samples3<double> acc = Samples3<double>::Constant(50, 3, fill);
    for (auto& run : runners<S>()) {
      INFO(run.name, ", acc = ", fill);
      const auto [out, skipped] = run.run(clean.gyro, acc);
      CHECK(out.validCount() == 0);
      CHECK(skipped == 50u);
      checkRows(out, 0.0);
    }
  }
}
