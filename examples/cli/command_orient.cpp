// imujoint orient --input F [--method robust|offline|imufilter|sora] [--rate HZ] --out F
// Orientation (body -> global, z up) and the up axis in the body frame for each
// row of a CSV naming t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z (rad/s, m/s²).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <imujoint/io/orient_csv.hpp>
#include <imujoint/orientation/error_state_kalman.hpp>
#include <imujoint/orientation/offline_smoother.hpp>
#include <imujoint/orientation/sora_integrator.hpp>
#include <imujoint/signal/sample_rate.hpp>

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

}  // namespace

void addOrientCommand(CLI::App& app) {
  auto options = std::make_shared<OrientOptions>();
  CLI::App* cmd = app.add_subcommand("orient", "orientation and up axis per sample (robust, offline, imufilter or sora)");
  cmd->add_option("--input", options->input, "CSV with t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z (rad/s, m/s^2)")
      ->required();
  cmd->add_option("--method", options->method, "robust (default, online), offline (smoother over the whole recording), imufilter (MATLAB defaults) "
                  "or sora (gyro only)")
      ->check(CLI::IsMember({"robust", "offline", "imufilter", "sora"}));
  CLI::Option* rateOption =
      cmd->add_option("--rate", options->rate, "sample rate in Hz (default: from the median step of t_s)");
  cmd->add_option("--out", options->out, "output CSV: t_s,qw,qx,qy,qz,up_x,up_y,up_z")->required();
  cmd->callback([options, rateOption]() {
    OrientOptions& o = *options;
    o.rateGiven = rateOption->count() > 0;
    const io::OrientInput in = io::readOrientCsv(o.input);
    double rate = o.rate;
    if (!o.rateGiven) rate = medianSampleRate(in.time, o.input);
    IMUJOINT_CHECK(std::isfinite(rate) && rate > 0, "--rate = ", rate, " Hz; expected a finite rate > 0");
    const double ts = 1.0 / rate;
    const Eigen::Index n = in.gyro.rows();
    ErrorStateKalmand::Quaternions quats(n, 4);
    Samples3<double> up(n, 3);
    if (o.method == "sora") {  // pure gyro integration (SORA, eqs. 5-7) from the first accelerometer tilt
      auto out = SoraIntegratord(ts).batch(in.gyro, in.acc);
      quats = std::move(out.quaternions);
      up = std::move(out.up);
    } else if (o.method == "offline") {  // forward and backward robust passes fused, zero-phase reference
      auto out = OfflineSmootherd(OfflineSmootherd::Params{}, ts).smooth(in.gyro, in.acc);
      quats = std::move(out.quaternions);
      up = std::move(out.up);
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
