#pragma once
/// \file
/// The header columns of a MetaBase CSV that carry meaning (docs/pipeline.md §1,
/// docs/file-formats.md): the unit of the three axis columns and the UTC offset
/// of the timestamp column.
///
/// MetaBase writes `x-axis (g)` for the accelerometer and `x-axis (deg/s)` for the
/// gyroscope (every MetaMotion export we know of, including the paper's data).
/// Files converted by other tools may carry SI units; these spellings are
/// accepted as well:
///
///     acceleration   g | m/s^2 | m/s² (UTF-8) | m/s2
///     angular rate   deg/s | °/s (UTF-8) | rad/s
///
/// The timestamp column is `timestamp (+hhmm)` or `timestamp (+hh:mm)` (hours
/// 0..23, minutes 0..59); a bare `timestamp` carries no offset. Split out of
/// metabase_csv.hpp so that the readers and writers share one table of units.
#include <cstdint>
#include <string>
#include <string_view>

#include "imujoint/core/types.hpp"

namespace imujoint::io {

/// Which family of units a MetaBase stream's values are in.
enum class MetabaseUnits {
  Native,  ///< g and deg/s, what MetaBase writes
  Si       ///< m/s² and rad/s
};

/// What an axis column's unit says about the stream.
struct MetabaseAxisUnit {
  bool angularRate = false;                  ///< false: acceleration, true: angular rate
  MetabaseUnits units = MetabaseUnits::Native;
};

/// The unit spelling written for a quantity (`g`, `m/s^2`, `deg/s`, `rad/s`).
inline const char* metabaseUnitText(bool angularRate, MetabaseUnits units) {
  if (angularRate) return units == MetabaseUnits::Si ? "rad/s" : "deg/s";
  return units == MetabaseUnits::Si ? "m/s^2" : "g";
}

/// Factor from the stream's units to the library's (m/s², rad/s).
inline double metabaseToSiFactor(bool angularRate, MetabaseUnits units) {
  if (units == MetabaseUnits::Si) return 1.0;
  return angularRate ? kRadPerDeg : kGravity;
}

/// The accepted spellings, for error messages.
inline const char* metabaseAcceptedUnits() { return "g, m/s^2, m/s\xC2\xB2, m/s2, deg/s, \xC2\xB0/s or rad/s"; }

/// Parses an axis column `<axis>-axis (<unit>)` (axis 'x', 'y' or 'z'); false when
/// the text is not such a column or the unit is not one of the accepted spellings.
inline bool parseMetabaseAxisColumn(std::string_view column, char axis, MetabaseAxisUnit& out) {
  const std::string prefix = std::string(1, axis) + "-axis (";
  if (column.size() < prefix.size() + 2 || column.substr(0, prefix.size()) != prefix || column.back() != ')')
    return false;
  const std::string_view unit = column.substr(prefix.size(), column.size() - prefix.size() - 1);
  struct Spelling {
    std::string_view text;
    bool angularRate;
    MetabaseUnits units;
  };
  static constexpr Spelling kSpellings[] = {
      {"g", false, MetabaseUnits::Native},          {"m/s^2", false, MetabaseUnits::Si},
      {"m/s\xC2\xB2", false, MetabaseUnits::Si},    {"m/s2", false, MetabaseUnits::Si},
      {"deg/s", true, MetabaseUnits::Native},       {"\xC2\xB0/s", true, MetabaseUnits::Native},
      {"rad/s", true, MetabaseUnits::Si}};
  for (const Spelling& s : kSpellings)
    if (unit == s.text) {
      out.angularRate = s.angularRate;
      out.units = s.units;
      return true;
    }
  return false;
}

/// Parses the timestamp column. `timestamp` alone: true, `hasOffset` false.
/// `timestamp (+hhmm)` or `(+hh:mm)`: true, the offset in minutes. Anything else
/// (another name, an offset that is not ±hh[:]mm with hh ≤ 23, mm ≤ 59): false.
inline bool parseMetabaseTimestampColumn(std::string_view column, bool& hasOffset, int& offsetMinutes) {
  hasOffset = false;
  if (column == "timestamp") return true;
  const std::string_view prefix = "timestamp (";
  if (column.size() < prefix.size() + 1 || column.substr(0, prefix.size()) != prefix || column.back() != ')')
    return false;
  const std::string_view t = column.substr(prefix.size(), column.size() - prefix.size() - 1);
  const bool colon = t.size() == 6;
  if ((t.size() != 5 && !colon) || (t[0] != '+' && t[0] != '-') || (colon && t[3] != ':')) return false;
  const std::string_view hh = t.substr(1, 2), mm = t.substr(colon ? 4 : 3, 2);
  for (std::string_view d : {hh, mm})
    for (char c : d)
      if (c < '0' || c > '9') return false;
  const int hours = 10 * (hh[0] - '0') + (hh[1] - '0'), minutes = 10 * (mm[0] - '0') + (mm[1] - '0');
  if (hours > 23 || minutes > 59) return false;
  offsetMinutes = (t[0] == '-' ? -1 : 1) * (60 * hours + minutes);
  hasOffset = true;
  return true;
}

}  // namespace imujoint::io
