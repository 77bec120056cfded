#pragma once
// The one way cats includes toml++.
// CATS_TOML_ASSERTS_OFF (the sanitize build, which compiles toml++ into cats): toml++'s own
// assertions are off, as in Debian's library, built with NDEBUG by gcc (for which
// TOML_ASSERT_ASSUME is a no-op). toml++ 3.3.0 asserts on some input that its parser then rejects
// with a syntax error ("[#", a time "T(7"); the undefined behaviour it can reach (an
// "unreachable" point, an out-of-bounds read) is what that build must catch, and UBSan and ASan
// still do.
#if defined(CATS_TOML_ASSERTS_OFF) && !defined(TOML_ASSERT)
#define TOML_ASSERT(expr) static_assert(true)
#endif
#include <toml++/toml.h>
