#include "core/check.h"

namespace hcrt::detail {

void check_failed(const char* file, int line, const char* condition, const std::string& operands) {
    std::fprintf(stderr, "hcrt: internal error at %s:%d: check failed: %s", file, line, condition);
    if (!operands.empty()) std::fprintf(stderr, " (%s)", operands.c_str());
    std::fprintf(stderr, "\n");
    std::abort();
}

}  // namespace hcrt::detail
