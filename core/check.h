#pragma once
// Invariant checks. A failed check is a bug in hcrt, never a user error: it prints the
// condition, both operands and where, then aborts. HCRT_DCHECK* compile away in release
// builds and are the ones to use inside tight loops.

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace hcrt::detail {

[[noreturn]] void check_failed(const char* file, int line, const char* condition,
                               const std::string& operands);

template <typename A, typename B>
std::string describe_operands(const A& a, const B& b) {
    std::ostringstream s;
    s << a << " vs " << b;
    return s.str();
}

}  // namespace hcrt::detail

#define HCRT_CHECK(cond)                                                          \
    do {                                                                          \
        if (!(cond)) ::hcrt::detail::check_failed(__FILE__, __LINE__, #cond, {}); \
    } while (false)

#define HCRT_CHECK_OP(a, op, b)                                                                \
    do {                                                                                       \
        const auto& hcrt_a_ = (a);                                                             \
        const auto& hcrt_b_ = (b);                                                             \
        if (!(hcrt_a_ op hcrt_b_))                                                             \
            ::hcrt::detail::check_failed(__FILE__, __LINE__, #a " " #op " " #b,                \
                                         ::hcrt::detail::describe_operands(hcrt_a_, hcrt_b_)); \
    } while (false)

#define HCRT_CHECK_EQ(a, b) HCRT_CHECK_OP(a, ==, b)
#define HCRT_CHECK_NE(a, b) HCRT_CHECK_OP(a, !=, b)
#define HCRT_CHECK_LT(a, b) HCRT_CHECK_OP(a, <, b)
#define HCRT_CHECK_LE(a, b) HCRT_CHECK_OP(a, <=, b)
#define HCRT_CHECK_GE(a, b) HCRT_CHECK_OP(a, >=, b)

#ifdef NDEBUG
#define HCRT_DCHECK(cond) ((void)0)
#define HCRT_DCHECK_LT(a, b) ((void)0)
#define HCRT_DCHECK_LE(a, b) ((void)0)
#else
#define HCRT_DCHECK(cond) HCRT_CHECK(cond)
#define HCRT_DCHECK_LT(a, b) HCRT_CHECK_LT(a, b)
#define HCRT_DCHECK_LE(a, b) HCRT_CHECK_LE(a, b)
#endif
