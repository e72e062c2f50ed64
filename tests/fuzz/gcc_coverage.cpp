// Coverage for libFuzzer in a g++ build (tests/fuzz/CMakeLists.txt). g++ has no -fsanitize=fuzzer, but
// its -fsanitize-coverage=trace-pc,trace-cmp emits the same callbacks clang's older instrumentation did:
// __sanitizer_cov_trace_pc() at every basic block, __sanitizer_cov_trace_cmp*() at every comparison.
// libFuzzer (libclang_rt.fuzzer, linked as a copy whose own trace_pc hook is made weak) still handles
// the comparisons (value profile, the table of recent compares); this file handles the blocks: each
// block's return address is hashed into an array of 8-bit counters in the section libFuzzer reads as
// "extra counters", which it turns into coverage features exactly like clang's inline counters.
//
// This file itself is compiled without coverage instrumentation (the hook must not call itself).
#include <cstddef>
#include <cstdint>

namespace {
constexpr unsigned counter_bits = 18;  // 256 Ki counters: few collisions for the instrumented code
}

extern "C" {

__attribute__((section("__libfuzzer_extra_counters"), used, visibility("default")))
std::uint8_t aippms_fuzz_block_counters[std::size_t{1} << counter_bits];

__attribute__((visibility("default"), no_sanitize_address, no_sanitize_undefined, no_sanitize("thread")))
void __sanitizer_cov_trace_pc() {
  const auto pc = reinterpret_cast<std::uintptr_t>(__builtin_return_address(0));
  // Fibonacci hashing: the top bits of pc * 2^64/phi spread neighbouring blocks over the array.
  aippms_fuzz_block_counters[(pc * 0x9E3779B97F4A7C15ull) >> (64 - counter_bits)]++;
}

// g++ also reports floating-point comparisons, which libFuzzer does not take: ignore them.
__attribute__((visibility("default"))) void __sanitizer_cov_trace_cmpf(float, float) {}
__attribute__((visibility("default"))) void __sanitizer_cov_trace_cmpd(double, double) {}

}  // extern "C"
