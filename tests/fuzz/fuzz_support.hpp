// Shared by the libFuzzer targets of tests/fuzz: a byte reader that turns fuzz input into typed
// fields (with a bias towards the values that break numeric code: NaN, inf, huge, negative, zero),
// and FUZZ_CHECK, an invariant that aborts with a message (libFuzzer then saves the input).
//
// Every target defines LLVMFuzzerTestOneInput. With -DECOFLIGHT_FUZZ=ON (clang) it is linked with
// libFuzzer; in the normal build the same source is linked with replay_main.cpp, which feeds it
// every file of its committed corpus (the ctests fuzz_replay.*).
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#define FUZZ_CHECK(cond, ...)                                                             \
  do {                                                                                    \
    if (!(cond)) {                                                                        \
      std::fprintf(stderr, "FUZZ_CHECK failed at %s:%d: %s\n  ", __FILE__, __LINE__, #cond); \
      std::fprintf(stderr, __VA_ARGS__);                                                  \
      std::fprintf(stderr, "\n");                                                         \
      std::abort();                                                                       \
    }                                                                                     \
  } while (0)

namespace ecoflight::fuzz {

/// Reads typed values from the fuzz input, front to back; past the end every read gives zeros.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}

  bool empty() const { return n_ == 0; }
  std::size_t left() const { return n_; }

  std::uint8_t u8() {
    if (n_ == 0) return 0;
    --n_;
    return *p_++;
  }
  template <class T>
  T raw() {
    T v{};
    const std::size_t k = sizeof(T) < n_ ? sizeof(T) : n_;
    if (k > 0) std::memcpy(&v, p_, k);
    p_ += k;
    n_ -= k;
    return v;
  }
  bool flag() { return (u8() & 1) != 0; }
  /// An integer in [lo, hi].
  std::int64_t in_range(std::int64_t lo, std::int64_t hi) {
    const auto span = static_cast<std::uint64_t>(hi - lo) + 1;
    const auto v = raw<std::uint32_t>();
    return span == 0 ? lo + static_cast<std::int64_t>(v) : lo + static_cast<std::int64_t>(v % span);
  }

  /// A double near `typical` most of the time, else one of the values that break numeric code.
  double number(double typical) {
    switch (u8() % 12) {
      case 0: return std::numeric_limits<double>::quiet_NaN();
      case 1: return std::numeric_limits<double>::infinity();
      case 2: return -std::numeric_limits<double>::infinity();
      case 3: return raw<double>();                       // any bit pattern (subnormals, NaN payloads)
      case 4: return (u8() & 1 ? 1.0 : -1.0) * 1e300;     // finite but absurd
      case 5: return 0.0;
      case 6: return -0.0;
      case 7: return -typical;
      case 8: return typical * static_cast<double>(static_cast<std::int8_t>(u8())) / 16.0;
      default: return typical + static_cast<double>(static_cast<std::int8_t>(u8())) / 64.0;
    }
  }
  /// An int64 that is usually small, sometimes an extreme.
  std::int64_t integer(std::int64_t typical) {
    switch (u8() % 8) {
      case 0: return std::numeric_limits<std::int64_t>::min();
      case 1: return std::numeric_limits<std::int64_t>::max();
      case 2: return raw<std::int64_t>();
      case 3: return -typical;
      case 4: return 0;
      default: return typical + static_cast<std::int8_t>(u8());
    }
  }
  std::string text(std::size_t max_len) {
    const std::size_t len = std::min<std::size_t>(u8() % (max_len + 1), n_);
    std::string s(reinterpret_cast<const char*>(p_), len);
    p_ += len;
    n_ -= len;
    return s;
  }
  std::string rest() {
    std::string s(reinterpret_cast<const char*>(p_), n_);
    p_ += n_;
    n_ = 0;
    return s;
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
};

}  // namespace ecoflight::fuzz
