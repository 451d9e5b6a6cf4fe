#pragma once
// Whether this test binary is built with AddressSanitizer (the "asan" preset). There, memory is freed
// into ASan's quarantine (RSS does not come back) and code runs 2-5x slower: tests check behaviour
// alike, and resource and rate figures only in the Release build, where the README's figures are made.
namespace lfd::test {
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif
#else
inline constexpr bool kSanitized = false;
#endif
}  // namespace lfd::test
