/// \file random.hpp
/// Reproducible random numbers. std::mt19937_64's output sequence is fixed by the C++ standard,
/// but std::uniform_real_distribution and std::normal_distribution are not, so results would
/// differ between libstdc++, libc++ and MSVC. Random applies its own transforms instead.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "morphage/core/error.hpp"

namespace morphage {

/// Seeded random source whose uniform, normal and integer draws are identical on every
/// standard library and platform for the same seed.
class Random {
public:
  explicit Random(std::uint64_t seed = 5489u) : engine_(seed) {}

  /// Re-seeds and drops any cached normal deviate.
  void seed(std::uint64_t s) {
    engine_.seed(s);
    hasSpare_ = false;
  }

  /// Raw 64 random bits.
  std::uint64_t bits() { return engine_(); }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return double(engine_() >> 11) * (1.0 / 9007199254740992.0); }

  /// Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }

  /// Uniform integer in [0, n), unbiased (rejection of the short last block).
  std::uint64_t uniformInt(std::uint64_t n) {
    if (n == 0) throw InvalidArgument("Random::uniformInt: n must be positive");
    const std::uint64_t limit = (~std::uint64_t(0) / n) * n;
    std::uint64_t x;
    do x = engine_(); while (x >= limit);
    return x % n;
  }

  /// Standard normal deviate (Marsaglia polar method; the second value is cached).
  double normal() {
    if (hasSpare_) {
      hasSpare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    hasSpare_ = true;
    return u * f;
  }

  /// Normal deviate with mean mu and standard deviation sigma.
  double normal(double mu, double sigma) { return mu + sigma * normal(); }

  /// A child seed for stream `index`, so parallel work can draw independently yet reproducibly
  /// (splitmix64 of the base seed and index).
  static std::uint64_t deriveSeed(std::uint64_t base, std::uint64_t index) {
    std::uint64_t z = base + 0x9E3779B97F4A7C15ull * (index + 1);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  /// Exposes the engine for algorithms that need a UniformRandomBitGenerator.
  std::mt19937_64& engine() { return engine_; }

private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool hasSpare_ = false;
};

}  // namespace morphage
