// Replays every input in tests/fuzz/corpus/<target>/ through the fuzz target of its
// reader (tests/fuzz/targets.hpp): the seeds and every crash input the fuzzers ever
// found (kept there once fixed) are regression tests in every build, including the
// ASan + UBSan preset. Only imujoint::Error may come out of a reader; the round-trip
// invariants must hold.
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <string>
#include <string_view>

#include "fuzz/targets.hpp"
#include "support.hpp"

namespace fs = std::filesystem;

TEST_CASE("fuzz corpora replay: every seed and past crash input is handled") {
  const fs::path corpus = fs::path(IMUJOINT_TEST_DATA_DIR).parent_path() / "fuzz" / "corpus";
  const std::map<std::string, std::function<void(std::string_view)>> targets = {
      {"metabase", imujoint::fuzz::metabase},
      {"reference", imujoint::fuzz::reference},
      {"orient", imujoint::fuzz::orient}};
  for (const auto& [name, target] : targets) {
    const fs::path dir = corpus / name;
    REQUIRE_MESSAGE(fs::is_directory(dir), dir.string());
    int inputs = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (!entry.is_regular_file()) continue;
      std::ifstream in(entry.path(), std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      INFO(entry.path().string());
      CHECK_NOTHROW(target(bytes));
      ++inputs;
    }
    CHECK(inputs >= 2);
  }
  // Every fuzz target has its corpus here (a new reader adds both).
  for (const auto& entry : fs::directory_iterator(corpus))
    CHECK_MESSAGE(targets.count(entry.path().filename().string()) == 1, entry.path().string());
}
