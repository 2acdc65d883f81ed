#include "common/core/check.hpp"

#include <cstdio>
#include <cstdlib>

namespace granair::core {

void assert_fail(const char* expr, SourceLocation where) {
    std::fprintf(stderr, "granair: internal error: assertion '%s' failed at %s:%u (%s)\n", expr,
                 where.file_name(), static_cast<unsigned>(where.line()), where.function_name());
    std::abort();
}

}  // namespace granair::core
