#pragma once
/// \file
/// Writes a simulated Session as a session directory (docs/file-formats.md, docs/simulator.md):
///
///     DIR/thigh_acc.csv thigh_gyro.csv shank_acc.csv shank_gyro.csv   MetaBase
///     DIR/reference.csv                                               optical reference
///     DIR/alignment/  the same five files for the alignment recording
///     DIR/truth.json  DIR/truth.csv                                   ground truth
///
/// The only sim header that uses io/ (the simulator itself depends on core only).
/// Every file goes through a temporary name and a rename; JSON through io::JsonWriter.
#include <filesystem>
#include <random>
#include <string>
#include <system_error>
#include <vector>

#include "imujoint/io/csv_text.hpp"
#include "imujoint/io/json_writer.hpp"
#include "imujoint/io/metabase_csv.hpp"
#include "imujoint/io/reference_csv.hpp"
#include "imujoint/sim/session_simulator.hpp"

namespace imujoint::sim {

namespace detail {

inline io::MetabaseStream toMetabase(const ImuStream& s, bool gyro, int utcOffsetMinutes) {
  io::MetabaseStream m;
  m.quantity = gyro ? io::MetabaseQuantity::AngularRate : io::MetabaseQuantity::Acceleration;
  m.utcOffsetMinutes = utcOffsetMinutes;
  m.epochMs = s.epochMs;
  m.values = s.values * (gyro ? kDegPerRad : 1.0 / kGravity);
  return m;
}

inline io::ReferenceTable toReference(const OpticalStream& o) {
  io::ReferenceTable t;
  t.time = o.clockTime;
  t.thigh = o.thigh;
  t.shank = o.shank;
  t.pedal = o.pedal;
  return t;
}

inline void writeRecording(const Recording& r, const std::filesystem::path& dir, int utcOffsetMinutes, bool reference) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  IMUJOINT_CHECK(!ec && std::filesystem::is_directory(dir), io::csvtext::printable(dir.string()),
                 ": cannot create the session directory (",
                 ec ? ec.message() : std::string("exists and is not a directory"), ")");
  io::writeMetabaseCsv(dir / "thigh_acc.csv", toMetabase(r.thigh.acc, false, utcOffsetMinutes));
  io::writeMetabaseCsv(dir / "thigh_gyro.csv", toMetabase(r.thigh.gyro, true, utcOffsetMinutes));
  io::writeMetabaseCsv(dir / "shank_acc.csv", toMetabase(r.shank.acc, false, utcOffsetMinutes));
  io::writeMetabaseCsv(dir / "shank_gyro.csv", toMetabase(r.shank.gyro, true, utcOffsetMinutes));
  if (reference) io::writeReferenceCsv(dir / "reference.csv", toReference(r.reference));
}

inline void imuJson(io::JsonWriter& j, const char* key, const ImuTruth& t, const Recording& trial, bool thigh) {
  const ImuRecording& r = thigh ? trial.thigh : trial.shank;
  j.open(key)
      .mat("mounting_rotation", t.mounting)
      .mat("misalignment_rotation", t.misalignment)
      .num("misalignment_angle_deg", t.misalignmentDeg)
      .vec("gyro_offset_deg_s", t.gyroOffset, kDegPerRad)
      .vec("gyro_bias_end_deg_s", t.gyroBiasEnd, kDegPerRad)
      .vec("gyro_scale", t.gyroScale)
      .vec("acc_offset_g", t.accOffset, 1.0 / kGravity)
      .vec("acc_scale", t.accScale)
      .integer("acc_first_epoch_ms", r.acc.epochMs.empty() ? 0 : r.acc.epochMs.front())
      .integer("gyro_first_epoch_ms", r.gyro.epochMs.empty() ? 0 : r.gyro.epochMs.front())
      .integer("acc_samples", static_cast<std::int64_t>(r.acc.epochMs.size()))
      .integer("gyro_samples", static_cast<std::int64_t>(r.gyro.epochMs.size()))
      .close();
}

}  // namespace detail

/// truth.json: see docs/simulator.md for every field.
inline std::string truthJson(const Session& s) {
  using io::JsonWriter;
  const SessionParams& p = s.params;
  const SessionTruth& t = s.truth;
  JsonWriter j;
  j.open();
  j.str("format", "imujoint-sim-truth-1").integer("seed", static_cast<std::int64_t>(s.seed));
  j.open("params")
      .num("pedalling_minutes", p.protocol.pedallingMinutes)
      .num("stationary_s", p.protocol.stationarySeconds)
      .num("cadence_target_rpm", p.cadence.targetRpm)
      .num("cadence_variation_rpm", p.cadence.variationRpm)
      .num("crank_length_m", p.leg.crankLength)
      .num("thigh_length_m", p.leg.thighLength)
      .num("shank_length_m", p.leg.shankLength)
      .vec("crank_centre_m", p.leg.crankCentre)
      .vec("hip_from_crank_m", p.leg.hip)
      .num("optical_rate_hz", p.optical.rateHz)
      .integer("start_epoch_ms", p.clock.startEpochMs)
      .integer("alignment_epoch_ms", p.clock.alignmentEpochMs)
      .close();
  j.open("trial")
      .num("duration_s", s.trial.duration)
      .num("stationary_start_s", 0.0)
      .num("pedalling_start_s", t.pedallingStart)
      .num("ramp_end_s", t.rampEnd)
      .num("cadence_mean_rpm", t.cadenceMeanRpm)
      .integer("cycles", t.cycleStarts.empty() ? 0 : static_cast<std::int64_t>(t.cycleStarts.size()) - 1)
      .num("peak_crank_deg", t.peakCrankDeg)
      .num("knee_min_deg", t.kneeMinDeg)
      .num("knee_max_deg", t.kneeMaxDeg);
  j.openArray("cycle_starts_s");
  for (double c : t.cycleStarts) j.num(c);
  j.closeArray().close();
  detail::imuJson(j, "thigh", t.thigh, s.trial, true);
  detail::imuJson(j, "shank", t.shank, s.trial, false);
  j.open("optical")
      .boolean("enabled", p.optical.enabled)
      .num("rate_hz", p.optical.rateHz)
      .num("clock_drift_ppm", t.opticalDriftPpm)
      .num("start_s", t.opticalStart)
      .integer("frames", static_cast<std::int64_t>(s.trial.reference.time.size()))
      .num("alignment_start_s", t.alignmentOpticalStart)
      .integer("alignment_frames", static_cast<std::int64_t>(s.alignment.reference.time.size()))
      .close();
  j.open("alignment").boolean("enabled", p.protocol.alignment).num("duration_s", s.alignment.duration);
  j.openArray("holds");
  for (int k = 0; k < (p.protocol.alignment ? 4 : 0); ++k) {
    j.open()
        .integer("state", k)
        .num("start_s", t.holdStart[static_cast<std::size_t>(k)])
        .num("end_s", t.holdEnd[static_cast<std::size_t>(k)])
        .quat("thigh_imu_q", t.thighHeld[static_cast<std::size_t>(k)])
        .quat("shank_imu_q", t.shankHeld[static_cast<std::size_t>(k)])
        .close();
  }
  j.closeArray().close().close();
  return j.text();
}

/// truth.csv: one row per trial thigh-gyro sample (docs/simulator.md).
inline std::string truthCsv(const Session& s) {
  const TruthSeries& t = s.truth.series;
  std::string out;
  out.reserve(128 + t.time.size() * 150);
  out += "epoch_ms,time_s,knee_deg,knee_imu_deg,crank_deg,cycle,cadence_rpm,"
         "thigh_qw,thigh_qx,thigh_qy,thigh_qz,shank_qw,shank_qx,shank_qy,shank_qz\n";
  using io::csvtext::appendFixed;
  for (std::size_t k = 0; k < t.time.size(); ++k) {
    io::csvtext::appendInt(out, t.epochMs[k]);
    out += ',';
    appendFixed(out, t.time[k], 3);
    out += ',';
    appendFixed(out, t.kneeDeg[k], 6);
    out += ',';
    appendFixed(out, t.kneeImuDeg[k], 6);
    out += ',';
    appendFixed(out, t.crankDeg[k], 6);
    out += ',';
    io::csvtext::appendInt(out, t.cycle[k]);
    out += ',';
    appendFixed(out, t.cadenceRpm[k], 6);
    for (const Quat<double>* q : {&t.thigh[k], &t.shank[k]}) {
      for (double v : {q->w(), q->x(), q->y(), q->z()}) {
        out += ',';
        appendFixed(out, v, 9);
      }
    }
    out += '\n';
  }
  return out;
}

/// What writeSession() does when the session directory exists and is not empty.
enum class OnExisting {
  Refuse,   ///< throw imujoint::Error and change nothing (the default)
  Replace,  ///< replace the whole directory (its other files go too)
};

namespace detail {

/// `message` with every occurrence of `from` replaced by `to`.
inline std::string replaceAll(std::string message, const std::string& from, const std::string& to) {
  for (std::size_t at = message.find(from); !from.empty() && at != std::string::npos;
       at = message.find(from, at + to.size()))
    message.replace(at, from.size(), to);
  return message;
}

}  // namespace detail

/// Writes the whole session directory (creating it and alignment/ when needed).
/// Everything is first written into a sibling staging directory and moved into
/// place only once all files exist, so a failure (full disk, bad path) leaves no
/// half-written session behind: `dir` is either untouched or complete. A symbolic
/// link is followed (the session goes to its target). An existing empty directory
/// is replaced; an existing non-empty one is refused unless `onExisting` is
/// OnExisting::Replace, which swaps the whole directory for the new session (the
/// old one is renamed aside, the new one renamed in, the old one removed), so no
/// stale file of an older session survives. Errors name `dir`, never the staging path.
inline void writeSession(const Session& s, const std::filesystem::path& dir,
                         OnExisting onExisting = OnExisting::Refuse) {
  namespace fs = std::filesystem;
  const std::string shown = io::csvtext::printable(dir.string());
  const fs::path given = io::csvtext::resolveOutputPath(dir);
  const fs::path target = given.has_filename() ? given : given.parent_path();  // "out/" -> "out"
  IMUJOINT_CHECK(!target.empty() && target.has_filename() && target.filename() != "." && target.filename() != "..",
                 shown, ": expected a session directory name");
  std::error_code ec;
  const fs::file_status st = fs::status(target, ec);
  IMUJOINT_CHECK(!fs::exists(st) || fs::is_directory(st), shown, ": is ", io::csvtext::fileKind(st),
                 "; expected a directory (or a new path) for the session");
  const bool existing = fs::exists(st);
  IMUJOINT_CHECK(!existing || onExisting == OnExisting::Replace || fs::is_empty(target, ec), shown,
                 ": exists and is not empty; expected a new or empty directory (OnExisting::Replace replaces it "
                 "whole)");
  ec.clear();
  if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
  IMUJOINT_CHECK(!ec && (!target.has_parent_path() || fs::is_directory(target.parent_path())), shown,
                 ": cannot create the session directory (", ec ? ec.message() : std::string("parent is not a directory"),
                 "); expected a writable path");
  const std::string suffix = std::to_string(std::random_device{}());
  fs::path staging = target, old = target;
  staging += ".partial-" + suffix;
  old += ".old-" + suffix;
  const auto writeAll = [&](const fs::path& into) {
    const int offset = s.params.clock.utcOffsetMinutes;
    detail::writeRecording(s.trial, into, offset, s.params.optical.enabled);
    if (s.params.protocol.alignment)
      detail::writeRecording(s.alignment, into / "alignment", offset, s.params.optical.enabled);
    io::csvtext::writeFileAtomically(into / "truth.json", truthJson(s));
    io::csvtext::writeFileAtomically(into / "truth.csv", truthCsv(s));
  };
  const std::string stagingShown = io::csvtext::printable(staging.string());
  const std::string targetShown = io::csvtext::printable(target.string());
  try {
    writeAll(staging);
    if (existing) {
      fs::rename(target, old);  // throws, with the staging directory removed below
      fs::rename(staging, target, ec);
      if (ec) {
        fs::rename(old, target);
        imujoint::detail::fail(shown, ": cannot move the new session into place (", ec.message(), ")");
      }
      fs::remove_all(old, ec);
    } else {
      fs::rename(staging, target);
    }
  } catch (const Error& e) {
    fs::remove_all(staging, ec);
    const std::string what = e.what();
    const std::string prefix = "imujoint: ";
    throw Error(detail::replaceAll(what.substr(what.rfind(prefix, 0) == 0 ? prefix.size() : 0), stagingShown,
                                   targetShown));
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(staging, ec);
    imujoint::detail::fail(shown, ": cannot write the session directory (", e.code().message(), ")");
  }
}

}  // namespace imujoint::sim
