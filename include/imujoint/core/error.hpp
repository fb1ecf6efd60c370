#pragma once
/// \file
/// Errors: user input is checked always (IMUJOINT_CHECK) and reported through
/// one cold helper; internal invariants are debug-only asserts (IMUJOINT_ASSERT).
#include <cassert>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace imujoint {

/// Every error imujoint raises for bad input. The message names the input,
/// the index or line where it went wrong, and what was expected.
class Error : public std::invalid_argument {
public:
  explicit Error(const std::string& what) : std::invalid_argument("imujoint: " + what) {}
};

namespace detail {

#if defined(__GNUC__) || defined(__clang__)
#define IMUJOINT_COLD __attribute__((cold, noinline))
#define IMUJOINT_UNLIKELY(x) __builtin_expect(!!(x), 0)
#else
#define IMUJOINT_COLD
#define IMUJOINT_UNLIKELY(x) (x)
#endif

/// The one place a user-input error is built and thrown (kept out of line so
/// the checks cost a compare and a branch on the hot path).
template <class... Parts>
[[noreturn]] IMUJOINT_COLD void fail(Parts&&... parts) {
  std::ostringstream message;
  (message << ... << std::forward<Parts>(parts));
  throw Error(message.str());
}

}  // namespace detail
}  // namespace imujoint

/// Always-on check of user input: `IMUJOINT_CHECK(ts > 0, "Ts = ", ts, ", expected > 0")`.
#define IMUJOINT_CHECK(condition, ...)                   \
  do {                                                   \
    if (IMUJOINT_UNLIKELY(!(condition))) {               \
      ::imujoint::detail::fail(__VA_ARGS__);             \
    }                                                    \
  } while (false)

/// Debug-only check of an internal invariant (never of user input).
#define IMUJOINT_ASSERT(condition) assert(condition)
