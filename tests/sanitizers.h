#pragma once
// Whether a test binary was built with AddressSanitizer. Its shadow memory, redzones and
// quarantine of freed blocks make resident-set figures measure the sanitizer, not the code, so
// tests that assert on RSS or peak memory skip their memory checks there; the Release run of
// the same tests makes them.

namespace subflow::testing_support {

#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kAddressSanitizer = true;
#else
inline constexpr bool kAddressSanitizer = false;
#endif
#else
inline constexpr bool kAddressSanitizer = false;
#endif

}  // namespace subflow::testing_support

/// Skips the current test under AddressSanitizer because it measures memory.
#define SKIP_MEMORY_MEASUREMENT_UNDER_ASAN()                                                         \
  do {                                                                                               \
    if (::subflow::testing_support::kAddressSanitizer)                                               \
      GTEST_SKIP() << "measures resident memory, which AddressSanitizer's shadow and quarantine inflate"; \
  } while (0)
