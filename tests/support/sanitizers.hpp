// Whether the tests are built with AddressSanitizer, for the few bounds that differ under it.
#pragma once

// GCC defines __SANITIZE_ADDRESS__; clang answers __has_feature(address_sanitizer) instead.
#if defined(__SANITIZE_ADDRESS__)
#define VBNOISE_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VBNOISE_TEST_ASAN 1
#endif
#endif
#ifndef VBNOISE_TEST_ASAN
#define VBNOISE_TEST_ASAN 0
#endif
