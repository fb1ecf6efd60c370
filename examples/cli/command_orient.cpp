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

#include "../sora_orientation.hpp"
#include "commands.hpp"

namespace imujoint::cli {
namespace {

/// Sample rates `orient` accepts [Hz]: below 1 Hz or above 10 kHz no IMU recording
/// is meant (t_s in ms, or a corrupted time column), and the filters' steps lose meaning.
constexpr double kMinRateHz = 1.0;
constexpr double kMaxRateHz = 10000.0;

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
  CLI::App* cmd = app.add_subcommand("orient", "orientation and up axis per sample (robust, imufilter or sora)");
  cmd->add_option("--input", options->input, "CSV with t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z (rad/s, m/s^2)")
      ->required();
  cmd->add_option("--method", options->method, "robust (default), imufilter (MATLAB defaults) or sora (gyro only)")
      ->check(CLI::IsMember({"robust", "imufilter", "sora"}));
  CLI::Option* rateOption =
      cmd->add_option("--rate", options->rate, "sample rate in Hz, 1 to 10000 (default: from the median step of t_s)");
  cmd->add_option("--out", options->out, "output CSV: t_s,qw,qx,qy,qz,up_x,up_y,up_z")->required();
  cmd->callback([options, rateOption]() {
    OrientOptions& o = *options;
    o.rateGiven = rateOption->count() > 0;
    if (o.rateGiven)
      IMUJOINT_CHECK(o.rate >= kMinRateHz && o.rate <= kMaxRateHz, "--rate = ", io::csvtext::numberText(o.rate),
                     " Hz; expected ", kMinRateHz, " to ", kMaxRateHz, " Hz");
    io::csvtext::checkOutputFile(o.out);  // before any work: --out must be a file (or a new name)
    const io::OrientInput in = io::readOrientCsv(o.input);
    double rate = o.rate;
    if (!o.rateGiven) {
      rate = io::medianSampleRate(in.time, o.input);
      IMUJOINT_CHECK(rate >= kMinRateHz && rate <= kMaxRateHz, io::csvtext::printable(o.input),
                     ": the median step of t_s gives a rate of ", io::csvtext::numberText(rate), " Hz; expected ",
                     kMinRateHz, " to ", kMaxRateHz, " Hz (t_s in seconds?), or give --rate");
    }
    const double ts = 1.0 / rate;
    const Eigen::Index n = in.gyro.rows();
    ErrorStateKalmand::Quaternions quats(n, 4);
    Samples3<double> up(n, 3);
    if (o.method == "sora") {  // pure gyro integration (SORA, eqs. 5-7) from the first accelerometer tilt
      auto out = examples::soraOrientation(in.gyro, in.acc, ts);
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
