#pragma once
// Two tiers of errors:
//  - check(cond, message...): always on; throws a typed granair::core::Error carrying the
//    message a user can act on and the source location for developers.
//  - GRANAIR_ASSERT(cond): debug-only, for programmer mistakes; aborts with the location.
#include <source_location>
#include <sstream>
#include <stdexcept>
#include <string>

namespace granair::core {

// std::source_location, or where the standard library lacks it (libstdc++ 12 under clang 14,
// which has no __builtin_source_location) the same members from the older builtins.
#if defined(__cpp_lib_source_location)
using SourceLocation = std::source_location;
#else
struct SourceLocation {
    static constexpr SourceLocation current(const char* file = __builtin_FILE(),
                                            const char* function = __builtin_FUNCTION(),
                                            unsigned line = __builtin_LINE()) noexcept {
        SourceLocation s;
        s.file_ = file;
        s.function_ = function;
        s.line_ = line;
        return s;
    }
    constexpr const char* file_name() const noexcept { return file_; }
    constexpr const char* function_name() const noexcept { return function_; }
    constexpr unsigned line() const noexcept { return line_; }
    constexpr unsigned column() const noexcept { return 0; }

  private:
    const char* file_ = "";
    const char* function_ = "";
    unsigned line_ = 0;
};
#endif

// The error a user sees. what() is the user-facing message, without the source location.
class Error : public std::runtime_error {
  public:
    explicit Error(const std::string& message, SourceLocation where = SourceLocation::current())
        : std::runtime_error(message), where_(where) {}
    const SourceLocation& where() const { return where_; }

  private:
    SourceLocation where_;
};

// Bad input (scene file, --set, command line): exit code 2, nothing started.
class InputError : public Error {
  public:
    using Error::Error;
};

namespace detail {
template <typename... Parts>
std::string concat(const Parts&... parts) {
    std::ostringstream os;
    os.precision(10);
    (os << ... << parts);
    return os.str();
}
}  // namespace detail

// check(cond, parts...): throws Error with the parts concatenated if cond is false.
// check_input(cond, parts...): the same with InputError (bad scene or command line).
// The message is only built when the check fails. Usage:
//   check(dt > 0, "dem.dt must be positive, got ", dt);
// (A class template with a deduction guide lets the source location follow the pack.)
template <typename... Parts>
struct check {
    check(bool cond, const Parts&... parts, SourceLocation where = SourceLocation::current()) {
        if (!cond) throw Error(detail::concat(parts...), where);
    }
};
template <typename... Parts>
check(bool, const Parts&...) -> check<Parts...>;

template <typename... Parts>
struct check_input {
    check_input(bool cond, const Parts&... parts,
                SourceLocation where = SourceLocation::current()) {
        if (!cond) throw InputError(detail::concat(parts...), where);
    }
};
template <typename... Parts>
check_input(bool, const Parts&...) -> check_input<Parts...>;

[[noreturn]] void assert_fail(const char* expr, SourceLocation where);

}  // namespace granair::core

#ifdef NDEBUG
#define GRANAIR_ASSERT(cond) ((void)0)
#else
#define GRANAIR_ASSERT(cond) \
    ((cond) ? (void)0        \
            : ::granair::core::assert_fail(#cond, ::granair::core::SourceLocation::current()))
#endif
