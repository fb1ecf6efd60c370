#pragma once
// Process memory as Linux reports it, for the memory counters of the benchmarks
// (0 where /proc is unavailable).
#include <cstdio>
#include <fstream>
#include <string>

namespace imujoint::bench {

/// Resident set size now, in kB (/proc/self/statm).
inline double residentKiB() {
  long pages = 0, resident = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return double(resident) * 4.0;
}

/// The resident high-water mark (VmHWM) in MB: the whole program's peak so far,
/// or since the last resetPeakResident().
inline double peakResidentMB() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmHWM:") {
      double kb = 0.0;
      status >> kb;
      return kb / 1024.0;
    }
    std::getline(status, key);
  }
  return 0.0;
}

/// Resets the high-water mark to the present resident size (Linux ≥ 4.0:
/// "5" to /proc/self/clear_refs), so peakResidentMB() measures one part alone.
/// False where the kernel does not offer it.
inline bool resetPeakResident() {
  std::FILE* f = std::fopen("/proc/self/clear_refs", "w");
  if (f == nullptr) return false;
  const bool ok = std::fputs("5", f) >= 0;
  return std::fclose(f) == 0 && ok;
}

}  // namespace imujoint::bench
