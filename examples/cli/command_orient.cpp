// imujoint orient --input F [--method robust|imufilter|sora] [--rate HZ] --out F
// Orientation (body -> global, z up) and the up axis in the body frame for each
// row of a CSV naming t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z (rad/s, m/s²).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include <imujoint/error_state_kalman.hpp>
#include <imujoint/io/orient_csv.hpp>
#include <imujoint/sora_rotation.hpp>

#include "commands.hpp"

namespace imujoint::cli {
namespace {

struct OrientOptions {
  std::string input;
  std::string out;
  std::string method = "robust";
  double rate = 0;
  bool rateGiven = false;  // otherwise from the median of diff(t_s)
};

double rateFromTime(const Series<double>& t, const std::string& path) {
  IMUJOINT_CHECK(t.size() >= 2, path, ": ", t.size(), " sample(s); expected at least 2 to derive the rate from t_s "
                 "(or give --rate)");
  std::vector<double> d;
  d.reserve(static_cast<std::size_t>(t.size() - 1));
  for (Eigen::Index i = 1; i < t.size(); ++i)
    if (std::isfinite(t(i)) && std::isfinite(t(i - 1))) d.push_back(t(i) - t(i - 1));
  IMUJOINT_CHECK(!d.empty(), path, ": t_s has no two consecutive finite times; expected timestamps (or give --rate)");
  std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
  const double dt = d[d.size() / 2];
  IMUJOINT_CHECK(std::isfinite(dt) && dt > 0, path, ": median time step of t_s = ", dt,
                 " s; expected increasing times (or give --rate)");
  return 1.0 / dt;
}


}  // namespace

void addOrientCommand(CLI::App& app) {
  auto options = std::make_shared<OrientOptions>();
  CLI::App* cmd = app.add_subcommand("orient", "orientation and up axis per sample (robust, imufilter or sora)");
  cmd->add_option("--input", options->input, "CSV with t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z (rad/s, m/s^2)")
      ->required();
  cmd->add_option("--method", options->method, "robust (default), imufilter (MATLAB defaults) or sora (gyro only)")
      ->check(CLI::IsMember({"robust", "imufilter", "sora"}));
  CLI::Option* rateOption =
      cmd->add_option("--rate", options->rate, "sample rate in Hz (default: from the median step of t_s)");
  cmd->add_option("--out", options->out, "output CSV: t_s,qw,qx,qy,qz,up_x,up_y,up_z")->required();
  cmd->callback([options, rateOption]() {
    OrientOptions& o = *options;
    o.rateGiven = rateOption->count() > 0;
    const io::OrientInput in = io::readOrientCsv(o.input);
    double rate = o.rate;
    if (!o.rateGiven) rate = rateFromTime(in.time, o.input);
    IMUJOINT_CHECK(std::isfinite(rate) && rate > 0, "--rate = ", rate, " Hz; expected a finite rate > 0");
    const double ts = 1.0 / rate;
    const Eigen::Index n = in.gyro.rows();
    ErrorStateKalmand::Quaternions quats(n, 4);
    Samples3<double> up(n, 3);
    if (o.method == "sora") {  // pure gyro integration (SORA, eqs. 5-7) from the first accelerometer tilt
      Quat<double> q = Quat<double>::Identity();
      bool started = false;
      const double nan = std::nan("");
      for (Eigen::Index i = 0; i < n; ++i) {
        const Eigen::Vector3d g = in.gyro.row(i).transpose(), a = in.acc.row(i).transpose();
        if (!started && a.allFinite() && a.squaredNorm() > 0) {
          q = Quat<double>::FromTwoVectors(a, Eigen::Vector3d::UnitZ());
          started = true;
        } else if (started && g.allFinite()) {
          q = (q * SoraRotation<double>(g, ts).quaternion()).normalized();
        }
        if (started) {
          quats.row(i) << q.w(), q.x(), q.y(), q.z();
          up.row(i) = (q.conjugate() * Eigen::Vector3d::UnitZ()).transpose();
        } else {
          quats.row(i).setConstant(nan);
          up.row(i).setConstant(nan);
        }
      }
    } else {
      ErrorStateKalmand::Params p;
      p.mode = o.method == "imufilter" ? EskfMode::Imufilter : EskfMode::Robust;
      ErrorStateKalmand filter(p, ts);
      auto out = filter.batch(in.gyro, in.acc);
      quats = std::move(out.quaternions);
      up = std::move(out.up);
      if (filter.skippedSamples() > 0)
        std::cerr << "orient: skipped " << filter.skippedSamples() << " non-finite sample(s) of " << n
                  << " (orientation held)\n";
    }
    io::writeOrientCsv(o.out, in.time, quats, up);
  });
}

}  // namespace imujoint::cli
