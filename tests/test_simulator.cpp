// The session simulator against physics and geometry it must obey, each checked
// against independently known truth (analytic geometry, gravity, clock arithmetic),
// not against the simulator's own printed output.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include <imujoint/io.hpp>
#include <imujoint/sim.hpp>
#include <imujoint/orientation/sora_rotation.hpp>

#include "support.hpp"

using namespace imujoint;
namespace fs = std::filesystem;

namespace {

sim::SessionParams shortSession(double minutes = 0.5, double stationary = 20.0) {
  sim::SessionParams p;
  p.protocol.stationarySeconds = stationary;
  p.protocol.pedallingMinutes = minutes;
  p.optical.leadSeconds = std::min(p.optical.leadSeconds, stationary);  // the reference starts while still
  return p;
}

fs::path scratchDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("imujoint_test_simulator_" + name);
  fs::remove_all(dir);
  return dir;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// Inner knee angle (deg) of a two-link leg whose hip-to-ankle distance is d (law of cosines).
double lawOfCosinesDeg(double l1, double l2, double d) {
  return std::acos((l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2)) * kDegPerRad;
}

}  // namespace

TEST_CASE("resting accelerometer reads 1 g in the written CSV (errors bounded by the error model)") {
  const sim::SessionParams p = shortSession(0.2);
  const sim::Session s = sim::simulate(p, 3);
  const fs::path dir = scratchDir("rest");
  sim::writeSession(s, dir);
  for (const char* file : {"thigh_acc.csv", "shank_acc.csv"}) {
    const io::MetabaseStream acc = io::readMetabaseCsv(dir / file);
    REQUIRE(acc.quantity == io::MetabaseQuantity::Acceleration);
    // Bound per sample: |S·g + b + n| − 1 ≤ scale + √3·offset + √3·(5σ + lsb/2 + 0.0005),
    // the last term the file's 3-decimal rounding of the quantised value.
    const sim::AccErrorModel& e = p.thigh.acc;
    const double bound = e.scaleErrorMax + std::sqrt(3.0) * (e.offsetMax + 5.0 * e.noise + 0.5 * e.lsb + 0.0005);
    int checked = 0;
    for (std::size_t k = 0; k < acc.size(); ++k) {
      if (acc.epochMs[k] - p.clock.startEpochMs > 19000) break;  // stationary part only
      const double magnitude = acc.values.row(static_cast<Eigen::Index>(k)).norm();
      CHECK(std::abs(magnitude - 1.0) <= bound);
      ++checked;
    }
    CHECK(checked > 1500);
  }
}

TEST_CASE("resting accelerometer with noise and quantisation only averages to 1 g") {
  sim::SessionParams p = shortSession(0.1);
  for (sim::ImuParams* imu : {&p.thigh, &p.shank}) {
    imu->acc.offsetMax = 0.0;
    imu->acc.scaleErrorMax = 0.0;
  }
  const sim::Session s = sim::simulate(p, 5);
  const fs::path dir = scratchDir("rest_clean");
  sim::writeSession(s, dir);
  for (const char* file : {"thigh_acc.csv", "shank_acc.csv"}) {
    const io::MetabaseStream acc = io::readMetabaseCsv(dir / file);
    double sum = 0.0;
    int n = 0;
    for (std::size_t k = 0; k < acc.size() && acc.epochMs[k] - p.clock.startEpochMs < 19000; ++k, ++n)
      sum += acc.values.row(static_cast<Eigen::Index>(k)).norm();
    // E|g + n| = 1 + σ² to first order (σ = 0.002 g: 4e-6); the mean of ~1900 samples has
    // SD σ/√n ≈ 5e-5 g; quantisation (1/2048 g) and the file's 3 decimals bias the
    // magnitude by far less than 5e-4 (σ spreads each over many steps, so they average out).
    CHECK(std::abs(sum / n - 1.0) < 5e-4);
  }
}

TEST_CASE("over whole crank cycles the lab-frame acceleration averages to zero (the sensor comes back)") {
  sim::SessionParams p = shortSession(0.5, 5.0);
  p.thigh = sim::ImuParams::ideal();
  p.shank = sim::ImuParams::ideal();
  p.cadence.variationRpm = 0.0;  // same speed every cycle: velocity returns exactly
  const sim::Session s = sim::simulate(p, 9);
  const double t0 = s.truth.cycleStarts[3], t1 = s.truth.cycleStarts[s.truth.cycleStarts.size() - 2];
  for (const sim::ImuStream* acc : {&s.trial.thigh.acc, &s.trial.shank.acc}) {
    // ∫(R·f − g·e_z) dt = Δv ≈ 0 between equal crank phases. Sample k is the mean of f over
    // (t_k-1, t_k], so the midpoint rule turns it by the orientation halfway (slerp of the two stamps);
    // the rule's own error over jittered 8–12 ms steps is far below the 0.05 m/s² allowed for the mean.
    Vec3<double> integral = Vec3<double>::Zero();
    double peak = 0.0;
    for (std::size_t k = 1; k < acc->time.size(); ++k) {
      if (acc->time[k - 1] < t0 || acc->time[k] > t1) continue;
      const Quat<double> mid = acc->orientation[k - 1].slerp(0.5, acc->orientation[k]);
      const Vec3<double> lab = mid * acc->values.row(static_cast<Eigen::Index>(k)).transpose() - Vec3<double>(0, 0, kGravity);
      integral += lab * (acc->time[k] - acc->time[k - 1]);
      peak = std::max(peak, lab.norm());
    }
    CHECK(peak > 2.0);  // the sensor really accelerates (a wrong gravity sign would read ~2 g here)
    CHECK((integral / (t1 - t0)).norm() < 0.05);
  }
}

TEST_CASE("noise-free accelerometer = the mean of Rᵀ(p̈ + g·e_z) over the interval ending at the sample, p̈ from the sensor's path differenced in time") {
  sim::SessionParams p = shortSession(0.2, 3.0);
  p.thigh = sim::ImuParams::ideal();
  p.shank = sim::ImuParams::ideal();
  const sim::Session s = sim::simulate(p, 59);
  const sim::TruthModel model(s);
  // The sensor's position from the leg pose at any instant (thigh: from the knee up the
  // thigh; shank: from the ankle up the shank; then out along the lateral axis).
  auto position = [&](bool thigh, double t) {
    const sim::LegPose pose = model.pose(t);
    const Mat3<double>& seg = thigh ? pose.thigh : pose.shank;
    const Vec3<double>& distal = thigh ? pose.knee : pose.ankle;
    const double length = thigh ? p.leg.thighLength : p.leg.shankLength;
    return Vec3<double>(distal + p.thigh.positionFraction * length * seg.col(0) + p.thigh.lateralOffset * seg.col(2));
  };
  int checked = 0;
  for (const bool thigh : {true, false}) {
    const sim::ImuStream& acc = thigh ? s.trial.thigh.acc : s.trial.shank.acc;
    const sim::LegPose pose0 = model.pose(acc.time[0]);
    // the IMU's fixed rotation on its segment, from the first stamp
    const Mat3<double> mount = (thigh ? pose0.thigh : pose0.shank).transpose() * acc.orientation[0].toRotationMatrix();
    for (std::size_t k = 7; k < acc.time.size(); k += 7) {
      // Central second difference in time: error h²/12·|p''''| ≈ 1e-4 m/s² here; the mean over the
      // interval by the midpoint rule on 40 points (error below 1e-4 m/s² at 8–12 ms).
      const double h = 1e-3, t0 = acc.time[k - 1], t1 = acc.time[k];
      Vec3<double> expected = Vec3<double>::Zero();
      const int points = 40;
      for (int j = 0; j < points; ++j) {
        const double t = t0 + (j + 0.5) * (t1 - t0) / points;
        const Vec3<double> a = (position(thigh, t + h) - 2.0 * position(thigh, t) + position(thigh, t - h)) / (h * h);
        const sim::LegPose pose = model.pose(t);
        const Mat3<double> r = (thigh ? pose.thigh : pose.shank) * mount;
        expected += r.transpose() * (a + Vec3<double>(0, 0, kGravity)) / points;
      }
      IMUJOINT_CHECK_NEAR(acc.values.row(static_cast<Eigen::Index>(k)).transpose(), expected, 2e-3);
      ++checked;
    }
  }
  CHECK(checked > 400);  // spin-up (large crank acceleration) and steady pedalling included
}

TEST_CASE("noise-free gyro integrated from the true start orientation stays on the true orientation") {
  sim::SessionParams p = shortSession(0.5, 2.0);
  p.thigh = sim::ImuParams::ideal();
  p.shank = sim::ImuParams::ideal();
  p.clock.intervalMinMs = 1;  // 1 kHz, so the integration error itself is negligible
  p.clock.intervalMaxMs = 2;
  p.optical.enabled = false;
  p.protocol.alignment = false;
  const sim::Session s = sim::simulate(p, 11);
  for (const sim::ImuStream* g : {&s.trial.thigh.gyro, &s.trial.shank.gyro}) {
    Quat<double> q = g->orientation.front();
    double worst = 0.0, bound = 0.0, travelled = 0.0;
    for (std::size_t k = 0; k + 1 < g->time.size(); ++k) {
      const double dt = g->time[k + 1] - g->time[k];
      const Vec3<double> w0 = g->values.row(static_cast<Eigen::Index>(k)).transpose();
      const Vec3<double> w1 = g->values.row(static_cast<Eigen::Index>(k + 1)).transpose();
      // Sample k+1 is the mean body rate over (t_k, t_k+1] (the sensor convention), so the step is eq. 4
      // with that sample alone.
      q = (q * SoraRotationd(w1, dt).quaternion()).normalized();
      worst = std::max(worst, q.angularDistance(g->orientation[k + 1]));
      travelled += w0.norm() * dt;
      // The rotation over a step is exp of the mean rate only when the rate's axis is fixed: the local
      // error is the coning term, ≤ dt³/12·|ω|·|ω̇|, with ω̇ from the samples (the Simpson quadrature of the
      // mean adds dt⁵/2880·|ω⁗|, below 1e-13 rad here). Summed without cancellation: a worst case, not a fit.
      if (k > 0) {
        const double dtm = g->time[k] - g->time[k - 1];
        const Vec3<double> wm = g->values.row(static_cast<Eigen::Index>(k - 1)).transpose();
        const Vec3<double> d1 = (w1 - wm) / (dt + dtm);
        bound += dt * dt * dt / 12.0 * w0.norm() * d1.norm();
      }
    }
    INFO("integrated error " << worst << " rad, bound " << bound << " rad, travelled " << travelled << " rad");
    CHECK(travelled > 50.0);  // it really moved (≈ 45 cycles)
    CHECK(worst <= bound + 1e-9);
    CHECK(worst < 1e-3);
  }
}

TEST_CASE("optical clock drift of d ppm shifts the reference by d·1e-6·T·fs samples after T") {
  sim::SessionParams p = shortSession(2.0, 10.0);
  p.optical.clockDriftPpm = 1000.0;
  p.optical.orientationNoiseDeg = 0.0;
  p.optical.pedalNoise = 0.0;
  p.optical.occlusionsPerMinute = 0.0;
  p.protocol.alignment = false;
  const sim::Session s = sim::simulate(p, 13);
  const sim::OpticalStream& ref = s.trial.reference;
  const sim::TruthSeries& truth = s.truth.series;
  const Vec3<double> c = p.leg.crankCentre;
  // Unwrapped crank angle of the pedal marker, frame by frame (paper eq. 16).
  std::vector<double> markerAngle(ref.clockTime.size());
  for (std::size_t k = 0; k < markerAngle.size(); ++k) {
    const double a = std::atan2(ref.pedal(static_cast<Eigen::Index>(k), 0) - c.x(),
                                ref.pedal(static_cast<Eigen::Index>(k), 2) - c.z());
    markerAngle[k] = k == 0 ? a : markerAngle[k - 1] + std::remainder(a - markerAngle[k - 1], 2.0 * kPi);
  }
  // Truth crank angle (unwrapped) on the IMU clock.
  std::vector<double> crank(truth.time.size());
  for (std::size_t k = 0; k < crank.size(); ++k) {
    const double a = truth.crankDeg[k] * kRadPerDeg;
    crank[k] = k == 0 ? a : crank[k - 1] + std::remainder(a - crank[k - 1], 2.0 * kPi);
  }
  const double offset = markerAngle.front() - crank.front();  // both still at the start
  for (double elapsed : {60.0, 120.0}) {
    // A receiver that ignores the drift puts frame k at IMU time start + k / fs; after T
    // seconds the optical clock has counted d·1e-6·T·fs frames more.
    const auto k = static_cast<std::size_t>(elapsed * p.optical.rateHz);
    const double naiveTime = s.truth.opticalStart + static_cast<double>(k) / p.optical.rateHz;
    const auto it = std::lower_bound(truth.time.begin(), truth.time.end(), naiveTime);
    const auto i = static_cast<std::size_t>(it - truth.time.begin());
    const double f = (naiveTime - truth.time[i - 1]) / (truth.time[i] - truth.time[i - 1]);
    const double target = crank[i - 1] + f * (crank[i] - crank[i - 1]) + offset;
    // Fractional frame where the marker reaches that crank angle.
    const auto jt = std::lower_bound(markerAngle.begin(), markerAngle.end(), target);
    const auto j = static_cast<std::size_t>(jt - markerAngle.begin());
    const double frame = static_cast<double>(j - 1) + (target - markerAngle[j - 1]) / (markerAngle[j] - markerAngle[j - 1]);
    const double expected = 1000.0 * 1e-6 * elapsed * p.optical.rateHz;  // 6 and 12 frames
    INFO("after " << elapsed << " s: shift " << frame - static_cast<double>(k) << " frames, expected " << expected);
    CHECK(std::abs(frame - static_cast<double>(k) - expected) < 0.05);
  }
  // The frame count over the recording carries the same surplus.
  const double span = s.trial.duration - s.truth.opticalStart;
  const double surplus = static_cast<double>(ref.clockTime.size()) - span * p.optical.rateHz;
  CHECK(surplus - 1000e-6 * span * p.optical.rateHz >= 0.0);  // frames counted from frame 0: +1 at most
  CHECK(surplus - 1000e-6 * span * p.optical.rateHz <= 1.0 + 1e-9);
}

TEST_CASE("the default drift reproduces the paper's 7 samples over 124,000") {
  const sim::SessionParams p;
  CHECK(std::round(p.optical.clockDriftPpm * 1e-6 * 124000.0) == 7.0);
}

TEST_CASE("knee angle range equals the two-link geometry's law-of-cosines extremes") {
  sim::SessionParams p = shortSession(0.5, 2.0);
  // Keep the hip-ankle distance a function of the crank circle only (sway does not change
  // it; tibial rotation and ankling would): the extremes are then analytic.
  p.leg.anklingDeg = 0.0;
  p.leg.pelvisAmplitude.setZero();
  p.leg.tibialRotationDeg = 0.0;
  const sim::Session s = sim::simulate(p, 17);
  const sim::LegGeometry& g = p.leg;
  // The ankle runs on a circle of radius r about crank centre + foot offset, in the plane
  // y = pedalLateral; the hip is at in-plane distance rho and lateral distance dy from its centre.
  const double dx = g.hip.x() - g.footOffset.x(), dz = g.hip.z() - g.footOffset.y();
  const double rho = std::hypot(dx, dz), dy = g.hip.y() - g.pedalLateral;
  const double dMax = std::hypot(dy, rho + g.crankLength), dMin = std::hypot(dy, rho - g.crankLength);
  const double kneeMax = lawOfCosinesDeg(g.thighLength, g.shankLength, dMax);
  const double kneeMin = lawOfCosinesDeg(g.thighLength, g.shankLength, dMin);
  CHECK(std::abs(s.truth.kneeMaxDeg - kneeMax) < 1e-6);
  CHECK(std::abs(s.truth.kneeMinDeg - kneeMin) < 1e-6);
  // The sampled truth reaches both within what 10 ms of sampling can miss near an extreme
  // (½·|α''|·(ω·5 ms)² ≈ 0.05° for a ±40° swing at 9.4 rad/s; 0.2° allowed).
  const auto [lo, hi] = std::minmax_element(s.truth.series.kneeDeg.begin(), s.truth.series.kneeDeg.end());
  CHECK(*hi <= kneeMax + 1e-9);
  CHECK(*lo >= kneeMin - 1e-9);
  CHECK(*hi > kneeMax - 0.2);
  CHECK(*lo < kneeMin + 0.2);
  // Peak extension where the ankle is farthest from the hip: crank angle of the ankle
  // circle's point opposite the hip.
  const double psiFar = std::atan2(-dx, -dz) * kDegPerRad;
  CHECK(std::abs(std::remainder(s.truth.peakCrankDeg - psiFar, 360.0)) < 1e-3);
}

TEST_CASE("TruthModel evaluates the same truth as the session's truth series, at any time") {
  const sim::Session s = sim::simulate(shortSession(0.2, 5.0), 47);
  const sim::TruthModel model(s);
  const sim::TruthSeries& t = s.truth.series;
  for (std::size_t k = 0; k < t.time.size(); k += 97) {
    CHECK(model.timeOfEpoch(t.epochMs[k]) == doctest::Approx(t.time[k]).epsilon(1e-12));
    CHECK(model.kneeDeg(t.time[k]) == t.kneeDeg[k]);
    CHECK(model.kneeImuDeg(t.time[k]) == t.kneeImuDeg[k]);
    CHECK(model.crankDeg(t.time[k]) == t.crankDeg[k]);
    CHECK(model.cadenceRpm(t.time[k]) == t.cadenceRpm[k]);
  }
}

TEST_CASE("the default geometry bends the knee from about 65 to about 145 degrees") {
  const sim::Session s = sim::simulate(shortSession(0.2, 2.0), 1);
  CHECK(s.truth.kneeMinDeg > 60.0);
  CHECK(s.truth.kneeMinDeg < 70.0);
  CHECK(s.truth.kneeMaxDeg > 140.0);
  CHECK(s.truth.kneeMaxDeg < 150.0);
}

TEST_CASE("constant cadence: every cycle between knee-angle peaks lasts 60/rpm seconds") {
  sim::SessionParams p = shortSession(1.0, 5.0);
  p.cadence.variationRpm = 0.0;
  p.cadence.targetRpm = 84.0;
  const sim::Session s = sim::simulate(p, 19);
  const auto& c = s.truth.cycleStarts;
  int checked = 0;
  for (std::size_t k = 0; k + 1 < c.size(); ++k) {
    if (c[k] < s.truth.rampEnd) continue;
    CHECK(60.0 / (c[k + 1] - c[k]) == doctest::Approx(84.0).epsilon(1e-7));
    ++checked;
  }
  // 60 s at 84 rpm, less the spin-up: 82..84 complete cycles.
  CHECK(checked >= 80);
  CHECK(checked <= 84);
  // Each boundary is a knee-angle peak: the truth series is larger there than 50 ms around.
  const sim::TruthSeries& t = s.truth.series;
  for (std::size_t k = 1; k + 1 < c.size(); ++k) {
    const auto at = [&](double time) {
      const auto i = static_cast<std::size_t>(std::lower_bound(t.time.begin(), t.time.end(), time) - t.time.begin());
      return t.kneeDeg[std::min(i, t.time.size() - 1)];
    };
    CHECK(at(c[k]) > at(c[k] - 0.05));
    CHECK(at(c[k]) > at(c[k] + 0.05));
  }
}

TEST_CASE("varying cadence: per-cycle cadence stays within the variation's bound, and the pedal marker agrees") {
  sim::SessionParams p = shortSession(4.0, 5.0);
  p.protocol.alignment = false;
  const sim::Session s = sim::simulate(p, 23);
  const auto& c = s.truth.cycleStarts;
  // Four sinusoids of amplitude σ·√(2/4): |cadence − target| ≤ σ·√8 at every instant,
  // hence also for every cycle's mean.
  const double bound = p.cadence.variationRpm * std::sqrt(8.0);
  double sum = 0.0, sum2 = 0.0;
  int n = 0;
  for (std::size_t k = 0; k + 1 < c.size(); ++k) {
    if (c[k] < s.truth.rampEnd) continue;
    const double rpm = 60.0 / (c[k + 1] - c[k]);
    CHECK(std::abs(rpm - p.cadence.targetRpm) <= bound + 1e-9);
    sum += rpm;
    sum2 += rpm * rpm;
    ++n;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  CHECK(std::abs(mean - p.cadence.targetRpm) < bound);
  CHECK(sd > 0.1);  // it does vary
  CHECK(sd < bound);
  // Revolutions of the optical pedal marker over the pedalling part: the same cadence.
  const sim::OpticalStream& ref = s.trial.reference;
  const Vec3<double> cc = p.leg.crankCentre;
  double turned = 0.0, prev = 0.0;
  double first = -1.0, last = -1.0;
  for (std::size_t k = 0; k < ref.time.size(); ++k) {
    if (!ref.pedal.row(static_cast<Eigen::Index>(k)).allFinite()) continue;
    if (ref.time[k] < c.front() || ref.time[k] > c.back()) continue;
    const double a = std::atan2(ref.pedal(static_cast<Eigen::Index>(k), 0) - cc.x(),
                                ref.pedal(static_cast<Eigen::Index>(k), 2) - cc.z());
    if (first >= 0.0) turned += std::remainder(a - prev, 2.0 * kPi);
    if (first < 0.0) first = ref.time[k];
    last = ref.time[k];
    prev = a;
  }
  const double markerRpm = turned / (2.0 * kPi) / (last - first) * 60.0;
  const double cycleRpm = static_cast<double>(c.size() - 1) / (c.back() - c.front()) * 60.0;
  CHECK(markerRpm == doctest::Approx(cycleRpm).epsilon(2e-3));
}

TEST_CASE("the same seed gives byte-identical files, another seed different ones") {
  const sim::SessionParams p = shortSession(0.2, 5.0);
  const fs::path a = scratchDir("seed_a"), b = scratchDir("seed_b"), c = scratchDir("seed_c");
  sim::writeSession(sim::simulate(p, 2024), a);
  sim::writeSession(sim::simulate(p, 2024), b);
  sim::writeSession(sim::simulate(p, 2025), c);
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), a);
    INFO(rel.string());
    const std::string bytes = slurp(entry.path());
    CHECK(bytes.size() > 100);
    CHECK(bytes == slurp(b / rel));
    CHECK(bytes != slurp(c / rel));
    ++files;
  }
  CHECK(files == 12);  // 5 + 5 in alignment/ + truth.json + truth.csv
}

TEST_CASE("without optical system and alignment recording only the IMU files and the truth are written") {
  sim::SessionParams p = shortSession(0.1, 5.0);
  p.optical.enabled = false;
  p.protocol.alignment = false;
  const fs::path dir = scratchDir("imu_only");
  sim::writeSession(sim::simulate(p, 53), dir);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"shank_acc.csv", "shank_gyro.csv", "thigh_acc.csv", "thigh_gyro.csv",
                                          "truth.csv", "truth.json"});
  const std::string json = slurp(dir / "truth.json");
  CHECK(json.find("nan") == std::string::npos);
  CHECK(json.find("\"enabled\": false") != std::string::npos);
}

TEST_CASE("eqs. 1-3 on the true gravity give the true knee angle exactly for a hinge knee, nearly otherwise") {
  sim::SessionParams p = shortSession(0.3, 2.0);
  p.thigh = sim::ImuParams::ideal();
  p.shank = sim::ImuParams::ideal();
  const auto paperAngleError = [](const sim::Session& s) {
    double worst = 0.0;
    const sim::TruthSeries& t = s.truth.series;
    for (std::size_t k = 0; k < t.time.size(); ++k) {
      const Vec3<double> g1 = t.thigh[k].conjugate() * Vec3<double>::UnitZ();  // gravity reaction in the body frame
      const Vec3<double> g2 = t.shank[k].conjugate() * Vec3<double>::UnitZ();
      const double beta = std::abs(std::atan(g1.y() / g1.x()));  // eq. 2
      const double gamma = std::atan(g2.y() / g2.x());           // eq. 3
      const double alpha = (kPi - beta - gamma) * kDegPerRad;    // eq. 1
      worst = std::max(worst, std::abs(alpha - t.kneeDeg[k]));
    }
    return worst;
  };
  // Tibial rotation and knee sway present: approximate, within a few degrees.
  const double withTwist = paperAngleError(sim::simulate(p, 29));
  CHECK(withTwist < 3.0);
  CHECK(withTwist > 0.01);  // and really not exact
  // Pure hinge (sway and pelvis motion kept: they tilt the hinge plane, which eqs. 1-3 tolerate).
  p.leg.tibialRotationDeg = 0.0;
  CHECK(paperAngleError(sim::simulate(p, 29)) < 1e-9);
}

TEST_CASE("reference rigid bodies are the IMU orientations times the misalignment (R_rb = R_imu·M, 1-4 deg)") {
  sim::SessionParams p = shortSession(0.2, 10.0);
  p.optical.orientationNoiseDeg = 0.0;
  p.optical.occlusionsPerMinute = 0.0;
  const sim::Session s = sim::simulate(p, 31);
  // While sitting still, every IMU sample and every optical frame see the same pose.
  const Mat3<double> imuThigh = s.trial.thigh.gyro.orientation.front().toRotationMatrix();
  const Mat3<double> imuShank = s.trial.shank.gyro.orientation.front().toRotationMatrix();
  const Mat3<double> mThigh = imuThigh.transpose() * s.trial.reference.thigh.front();
  const Mat3<double> mShank = imuShank.transpose() * s.trial.reference.shank.front();
  IMUJOINT_CHECK_NEAR(mThigh, s.truth.thigh.misalignment, 1e-12);
  IMUJOINT_CHECK_NEAR(mShank, s.truth.shank.misalignment, 1e-12);
  for (const Mat3<double>& m : {mThigh, mShank}) {
    const double angle = Eigen::AngleAxisd(m).angle() * kDegPerRad;
    CHECK(angle >= 1.0 - 1e-9);
    CHECK(angle <= 4.0 + 1e-9);
  }
}

TEST_CASE("alignment recording: still holds, three distinct orientations, and eq. 12 holds with R_miss = M") {
  sim::SessionParams p = shortSession(0.1, 2.0);
  p.thigh = sim::ImuParams::ideal();
  p.shank = sim::ImuParams::ideal();
  p.optical.orientationNoiseDeg = 0.0;
  p.optical.occlusionsPerMinute = 0.0;
  const sim::Session s = sim::simulate(p, 37);
  const sim::SessionTruth& t = s.truth;
  struct Body {
    const sim::ImuRecording* imu;
    const std::vector<Mat3<double>>* ref;
    Mat3<double> m;
  };
  for (const Body& body : {Body{&s.alignment.thigh, &s.alignment.reference.thigh, t.thigh.misalignment},
                           Body{&s.alignment.shank, &s.alignment.reference.shank, t.shank.misalignment}}) {
    const sim::ImuStream& g = body.imu->gyro;
    // Integrate the gyro through the whole recording (eq. 4) from the first orientation; sample k+1 is
    // the mean rate over (t_k, t_k+1].
    std::vector<Quat<double>> integrated(g.time.size());
    integrated[0] = g.orientation[0];
    for (std::size_t k = 0; k + 1 < g.time.size(); ++k) {
      const Vec3<double> w = g.values.row(static_cast<Eigen::Index>(k + 1)).transpose();
      integrated[k + 1] = (integrated[k] * SoraRotationd(w, g.time[k + 1] - g.time[k]).quaternion()).normalized();
    }
    auto imuAt = [&](double time) {
      const auto i = static_cast<std::size_t>(std::lower_bound(g.time.begin(), g.time.end(), time) - g.time.begin());
      return integrated[i].toRotationMatrix();
    };
    auto refAt = [&](double time) {
      const auto& rt = s.alignment.reference.time;
      const auto i = static_cast<std::size_t>(std::lower_bound(rt.begin(), rt.end(), time) - rt.begin());
      return (*body.ref)[i];
    };
    std::array<Mat3<double>, 4> imuHeld, refHeld;
    for (std::size_t h = 0; h < 4; ++h) {
      const double mid = 0.5 * (t.holdStart[h] + t.holdEnd[h]);
      imuHeld[h] = imuAt(mid);
      refHeld[h] = refAt(mid);
      // Held: zero rate and the accelerometer is gravity only (1 g).
      const auto i = static_cast<std::size_t>(std::lower_bound(g.time.begin(), g.time.end(), mid) - g.time.begin());
      CHECK(g.values.row(static_cast<Eigen::Index>(i)).norm() < 1e-12);
      const auto j = static_cast<std::size_t>(
          std::lower_bound(body.imu->acc.time.begin(), body.imu->acc.time.end(), mid) - body.imu->acc.time.begin());
      CHECK(body.imu->acc.values.row(static_cast<Eigen::Index>(j)).norm() == doctest::Approx(kGravity).epsilon(1e-12));
    }
    for (std::size_t a = 1; a < 4; ++a) {
      for (std::size_t b = 0; b < a; ++b) {
        CHECK(Eigen::AngleAxisd(Mat3<double>(imuHeld[a].transpose() * imuHeld[b])).angle() > 20.0 * kRadPerDeg);
      }
      // docs/pipeline.md §5: R_miss·(O_ref[0]⁻¹·O_ref[s])·R_miss⁻¹ = O_gyro[s] with R_miss = M.
      const Mat3<double> oRef = refHeld[0].transpose() * refHeld[a];
      const Mat3<double> oGyro = imuHeld[0].transpose() * imuHeld[a];
      IMUJOINT_CHECK_NEAR(Mat3<double>(body.m * oRef * body.m.transpose()), oGyro, 1e-4);
    }
  }
}

TEST_CASE("IMU streams: 8-12 ms jittered integer-ms intervals, separate start epochs, quantised values") {
  const sim::SessionParams p = shortSession(0.2, 5.0);
  const sim::Session s = sim::simulate(p, 41);
  std::vector<std::int64_t> firsts;
  for (const sim::ImuStream* st : {&s.trial.thigh.acc, &s.trial.thigh.gyro, &s.trial.shank.acc, &s.trial.shank.gyro}) {
    firsts.push_back(st->epochMs.front());
    bool sawMin = false, sawMax = false;
    for (std::size_t k = 1; k < st->epochMs.size(); ++k) {
      const std::int64_t d = st->epochMs[k] - st->epochMs[k - 1];
      CHECK(d >= 8);
      CHECK(d <= 12);
      sawMin = sawMin || d == 8;
      sawMax = sawMax || d == 12;
    }
    CHECK(sawMin);
    CHECK(sawMax);
    const double rate = static_cast<double>(st->epochMs.size() - 1) * 1000.0 /
                        static_cast<double>(st->epochMs.back() - st->epochMs.front());
    CHECK(rate == doctest::Approx(100.0).epsilon(0.01));
  }
  std::sort(firsts.begin(), firsts.end());
  CHECK(std::unique(firsts.begin(), firsts.end()) - firsts.begin() >= 3);
  // BMI160 steps: gyro values are whole multiples of 1/16.4 deg/s (±2000 deg/s),
  // accelerometer values of 1/2048 g (±16 g).
  for (Eigen::Index k = 0; k < 200; ++k)
    for (int i = 0; i < 3; ++i) {
      const double dps = s.trial.thigh.gyro.values(k, i) * kDegPerRad * 16.4;
      CHECK(std::abs(dps - std::round(dps)) < 1e-6);
      const double g = s.trial.shank.acc.values(k, i) / kGravity * 2048.0;
      CHECK(std::abs(g - std::round(g)) < 1e-6);
    }
}

TEST_CASE("gyro offsets are within the configured ±1.5 deg/s and visible in the stationary mean") {
  const sim::SessionParams p = shortSession(0.1, 20.0);
  const sim::Session s = sim::simulate(p, 43);
  for (const auto& pair : {std::pair{&s.trial.thigh.gyro, &s.truth.thigh}, std::pair{&s.trial.shank.gyro, &s.truth.shank}}) {
    const sim::ImuStream* stream = pair.first;
    const sim::ImuTruth* truth = pair.second;  // (not a structured binding: the check macro captures it)
    CHECK((truth->gyroOffset.array().abs() <= 1.5 * kRadPerDeg).all());
    Vec3<double> mean = Vec3<double>::Zero();
    int n = 0;
    for (std::size_t k = 0; k < stream->time.size() && stream->time[k] < 19.0; ++k, ++n)
      mean += stream->values.row(static_cast<Eigen::Index>(k)).transpose();
    mean /= n;
    // Still: the mean is the offset plus the bias walk (0.001 deg/s/√s over 20 s ≈ 0.0045 deg/s)
    // plus noise/quantisation averaging (0.07/√1900 ≈ 0.002 deg/s): 0.02 deg/s allowed.
    IMUJOINT_CHECK_NEAR(mean * kDegPerRad, truth->gyroOffset * kDegPerRad, 0.02);
  }
}

// ---- bad parameters: one test each

TEST_CASE("bad parameters: negative thigh length") {
  sim::SessionParams p;
  p.leg.thighLength = -0.42;
  CHECK_THROWS_WITH_AS(sim::simulate(p, 1), doctest::Contains("thighLength = -0.42"), imujoint::Error);
}

TEST_CASE("bad parameters: zero crank length") {
  sim::SessionParams p;
  p.leg.crankLength = 0.0;
  CHECK_THROWS_WITH_AS(sim::simulate(p, 1), doctest::Contains("crankLength"), imujoint::Error);
}

TEST_CASE("bad parameters: a leg that cannot reach the pedal") {
  sim::SessionParams p;
  p.leg.hip.z() = 1.0;
  CHECK_THROWS_WITH_AS(sim::simulate(p, 1), doctest::Contains("cannot reach the pedal"), imujoint::Error);
}

TEST_CASE("bad parameters: a hip so low the leg cannot fold") {
  sim::SessionParams p;
  p.leg.thighLength = 0.6;
  p.leg.shankLength = 0.2;
  p.leg.hip = Vec3<double>(-0.1, -0.13, 0.25);
  CHECK_THROWS_WITH_AS(sim::simulate(p, 1), doctest::Contains("cannot fold"), imujoint::Error);
}

TEST_CASE("bad parameters: zero cadence") {
  sim::SessionParams p;
  p.cadence.targetRpm = 0.0;
  CHECK_THROWS_WITH_AS(sim::simulate(p, 1), doctest::Contains("targetRpm = 0"), imujoint::Error);
}

TEST_CASE("bad parameters: cadence variation that would stop the crank") {
  sim::SessionParams p;
  p.cadence.variationRpm = 40.0;
  CHECK_THROWS_WITH_AS(sim::simulate(p, 1), doctest::Contains("variationRpm = 40"), imujoint::Error);
}

TEST_CASE("bad parameters: zero IMU sample interval (zero rate)") {
  sim::SessionParams p;
  p.clock.intervalMinMs = 0;
  CHECK_THROWS_WITH_AS(sim::simulate(p, 1), doctest::Contains("zero sample rate"), imujoint::Error);
}

TEST_CASE("bad parameters: zero optical frame rate") {
  sim::SessionParams p;
  p.optical.rateHz = 0.0;
  CHECK_THROWS_WITH_AS(sim::simulate(p, 1), doctest::Contains("optical.rateHz = 0"), imujoint::Error);
}

TEST_CASE("bad parameters: non-positive pedalling minutes") {
  sim::SessionParams p;
  p.protocol.pedallingMinutes = -1.0;
  CHECK_THROWS_WITH_AS(sim::simulate(p, 1), doctest::Contains("pedallingMinutes = -1"), imujoint::Error);
}

TEST_CASE("bad parameters: negative gyro noise") {
  sim::SessionParams p;
  p.shank.gyro.noise = -0.1;
  CHECK_THROWS_WITH_AS(sim::simulate(p, 1), doctest::Contains("SessionParams.shank.gyro"), imujoint::Error);
}

TEST_CASE("bad parameters: misalignment range reversed") {
  sim::SessionParams p;
  p.optical.misalignmentMinDeg = 5.0;
  p.optical.misalignmentMaxDeg = 1.0;
  CHECK_THROWS_WITH_AS(sim::simulate(p, 1), doctest::Contains("misalignmentMinDeg"), imujoint::Error);
}

TEST_CASE("writeSession into an impossible place throws and leaves nothing behind") {
  const fs::path base = scratchDir("blocked");
  fs::create_directories(base);
  const fs::path file = base / "a_file";
  std::ofstream(file) << "not a directory";
  const fs::path dir = file / "session";  // below a regular file: cannot be created
  CHECK_THROWS_AS(sim::writeSession(sim::simulate(shortSession(0.1, 5.0), 3), dir), imujoint::Error);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(base)) names.push_back(e.path().filename().string());
  CHECK(names == std::vector<std::string>{"a_file"});  // no staging directory, no partial session
}

TEST_CASE("writeSession into an existing non-empty directory refuses, or replaces it whole") {
  const fs::path dir = scratchDir("existing");
  fs::create_directories(dir);
  std::ofstream(dir / "notes.txt") << "mine";
  std::ofstream(dir / "truth.json") << "stale";
  const sim::Session s = sim::simulate(shortSession(0.1, 5.0), 4);
  CHECK_THROWS_WITH_AS(sim::writeSession(s, dir), doctest::Contains("exists and is not empty"), imujoint::Error);
  CHECK(slurp(dir / "truth.json") == "stale");
  sim::writeSession(s, dir, sim::OnExisting::Replace);
  CHECK(!fs::exists(dir / "notes.txt"));
  CHECK(slurp(dir / "truth.json").find("imujoint-sim-truth-1") != std::string::npos);
  CHECK(fs::exists(dir / "alignment" / "reference.csv"));
  // only this directory's staging and old copies: other tests write sessions beside it at the same time
  for (const auto& e : fs::directory_iterator(dir.parent_path())) {
    const std::string name = e.path().filename().string();
    if (name.rfind(dir.filename().string() + ".", 0) != 0) continue;
    CHECK(name.find(".partial-") == std::string::npos);
    CHECK(name.find(".old-") == std::string::npos);
  }
}

namespace {

/// Every file under `a` has a byte-identical twin under `b`, and b has no other file.
int sameFiles(const fs::path& a, const fs::path& b) {
  int files = 0, inB = 0;
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), a);
    INFO(rel.string());
    REQUIRE(fs::exists(b / rel));
    CHECK(slurp(entry.path()) == slurp(b / rel));
    ++files;
  }
  for (const auto& entry : fs::recursive_directory_iterator(b)) inB += entry.is_regular_file() ? 1 : 0;
  CHECK(inB == files);
  return files;
}

}  // namespace

TEST_CASE("writeSimulatedSession writes, sample by sample, the files writeSession writes from memory, byte for byte") {
  // simulate() collects the same per-stream generators that writeSimulatedSession() streams, so
  // this checks what differs between the two: the row-by-row writers against the whole-table
  // ones, the truth rows computed per sample against the truth series, and the summary.
  struct Case {
    const char* name;
    bool optical, alignment;
    std::uint64_t seed;
    double minutes;
  };
  for (const Case c : {Case{"full", true, true, 2024, 0.3}, Case{"full_other_seed", true, true, 7, 0.2},
                       Case{"no_alignment", true, false, 11, 0.2}, Case{"imu_only", false, false, 53, 0.1}}) {
    CAPTURE(c.name);
    sim::SessionParams p = shortSession(c.minutes, 5.0);
    p.optical.enabled = c.optical;
    p.protocol.alignment = c.alignment;
    p.optical.occlusionsPerMinute = 30.0;  // many gaps, overlapping ones too, in every channel
    const sim::Session s = sim::simulate(p, c.seed);
    const fs::path memory = scratchDir(std::string("memory_") + c.name), streamed = scratchDir(std::string("streamed_") + c.name);
    sim::writeSession(s, memory);
    const sim::SessionSummary summary = sim::writeSimulatedSession(p, c.seed, streamed);
    CHECK(sameFiles(memory, streamed) == (c.alignment ? 12 : c.optical ? 7 : 6));
    // The summary is the session's: same counts, bias at the end and truth.json.
    const sim::SessionSummary expected = sim::summarise(s);
    CHECK(summary.trial.thighGyro.samples == s.trial.thigh.gyro.time.size());
    CHECK(summary.trial.shankAcc.firstEpochMs == s.trial.shank.acc.epochMs.front());
    CHECK(summary.trial.referenceFrames == s.trial.reference.time.size());
    CHECK(summary.trial.occludedThighFrames == expected.trial.occludedThighFrames);
    CHECK(summary.alignment.referenceFrames == s.alignment.reference.time.size());
    CHECK(summary.truth.shank.gyroBiasEnd == s.truth.shank.gyroBiasEnd);
    CHECK(summary.truth.cycleStarts == s.truth.cycleStarts);
    CHECK(summary.truth.series.time.empty());
    CHECK(sim::truthJson(summary) == sim::truthJson(s));
    if (c.optical) CHECK(expected.trial.occludedThighFrames > 0);
  }
}

TEST_CASE("writeSimulatedSession keeps writeSession's directory rules: refuses, replaces whole, leaves nothing behind") {
  const sim::SessionParams p = shortSession(0.1, 5.0);
  const fs::path dir = scratchDir("streamed_existing");
  fs::create_directories(dir);
  std::ofstream(dir / "notes.txt") << "mine";
  CHECK_THROWS_WITH_AS(sim::writeSimulatedSession(p, 4, dir), doctest::Contains("exists and is not empty"),
                       imujoint::Error);
  CHECK(slurp(dir / "notes.txt") == "mine");
  sim::writeSimulatedSession(p, 4, dir, sim::OnExisting::Replace);
  CHECK(!fs::exists(dir / "notes.txt"));
  CHECK(fs::exists(dir / "alignment" / "reference.csv"));
  const fs::path base = scratchDir("streamed_blocked");
  fs::create_directories(base);
  std::ofstream(base / "a_file") << "not a directory";
  CHECK_THROWS_AS(sim::writeSimulatedSession(p, 3, base / "a_file" / "session"), imujoint::Error);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(base)) names.push_back(e.path().filename().string());
  CHECK(names == std::vector<std::string>{"a_file"});
  sim::SessionParams bad = p;
  bad.leg.thighLength = -1.0;
  CHECK_THROWS_WITH_AS(sim::writeSimulatedSession(bad, 3, base / "bad"), doctest::Contains("thighLength"),
                       imujoint::Error);
  CHECK(!fs::exists(base / "bad"));
}

TEST_CASE("Random::skipNormals(n) leaves the source where n calls of normal() leave it") {
  for (const std::uint64_t n : {0u, 1u, 2u, 3u, 10u, 11u, 1001u}) {
    for (const int before : {0, 1}) {  // from a fresh source, and from one holding a spare value
      CAPTURE(n);
      CAPTURE(before);
      sim::Random drawn(99, 5), skipped(99, 5);
      for (int k = 0; k < before; ++k) {
        drawn.normal();
        skipped.normal();
      }
      for (std::uint64_t k = 0; k < n; ++k) drawn.normal();
      skipped.skipNormals(n);
      for (int k = 0; k < 5; ++k) CHECK(drawn.normal() == skipped.normal());
      CHECK(drawn.uniform() == skipped.uniform());
    }
  }
}
