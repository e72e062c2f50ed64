#pragma once
// Forced into fuzz_experiment's compile of framework/src/host/experiment.cpp with toml++ header-only: toml++'s
// internal assertions are off, as in the release build of libtomlplusplus that libaippms links (Debian
// builds it with NDEBUG). Otherwise the fuzzer stops at toml++ 3.3's over-strict debug assertion in
// parser::parse_key (a table header such as `[\x0e]`), for an input the release parser refuses with a
// proper parse error. Everything else keeps its assertions.
#define TOML_ASSERT(expr) static_assert(true)
