#pragma once
// Deterministic sample points in the unit cube [0,1)^3, addressed by index so
// that any shard (thread, MPI rank, resumed run) computes point i alone, in
// O(1) memory:
//   grid:  n1 x n2 x n3 nodes including both ends, index = (i1 n2 + i2) n3 + i3;
//   sobol: the first three Sobol' coordinates (direction numbers from the
//          primitive polynomials x+1 and x^2+x+1), randomised by a seeded
//          digital shift (XOR), so the point set stays a (t, s)-net;
//   lhs:   Latin hypercube: stratum pi_d(i) of n in dimension d, pi_d a seeded
//          pseudo-random permutation (a Feistel network with cycle walking),
//          jittered uniformly inside the stratum.
#include <array>
#include <cstdint>

namespace comanip {

enum class Sampler { grid, sobol, lhs };
const char* to_string(Sampler s);
Sampler sampler_from_string(const char* s);  ///< throws std::invalid_argument

/// Seeded 64-bit mixing function (splitmix64 finaliser).
std::uint64_t mix64(std::uint64_t x);

/// Pseudo-random permutation of [0, n), seeded.
class Permutation {
 public:
  Permutation(std::uint64_t n, std::uint64_t seed);
  std::uint64_t operator()(std::uint64_t i) const;

 private:
  std::uint64_t n_, half_bits_, mask_;
  std::array<std::uint64_t, 4> keys_;
};

class SamplePoints {
 public:
  /// grid uses dims; sobol and lhs use n. Throws std::invalid_argument for n <= 0.
  SamplePoints(Sampler s, std::array<long, 3> dims, long n, std::uint64_t seed);
  long size() const { return n_; }
  /// Point i in [0,1]^3 (grid nodes include 1).
  std::array<double, 3> operator()(long i) const;

 private:
  Sampler sampler_;
  std::array<long, 3> dims_;
  long n_;
  std::uint64_t seed_;
  std::array<std::uint32_t, 3> shift_;
  std::array<Permutation, 3> perm_;
};

}  // namespace comanip
