#include "comanip/analysis/sampling.hpp"

#include <cstring>
#include <fmt/format.h>
#include <stdexcept>

namespace comanip {
namespace {

// Sobol' direction numbers v_k = m_k 2^(32-k), k = 1..32, for
// dim 1: all m_k = 1 (van der Corput); dim 2: x + 1 (m_1 = 1);
// dim 3: x^2 + x + 1 (m_1 = 1, m_2 = 3); recurrence of Bratley & Fox.
std::array<std::array<std::uint32_t, 32>, 3> make_directions() {
  std::array<std::array<std::uint32_t, 32>, 3> v{};
  for (int k = 0; k < 32; ++k) v[0][k] = 1u << (31 - k);
  struct Poly { int degree; unsigned a; std::array<unsigned, 2> m; };
  const Poly polys[2] = {{1, 0u, {1u, 0u}}, {2, 1u, {1u, 3u}}};
  for (int d = 1; d < 3; ++d) {
    const Poly& p = polys[d - 1];
    const int s = p.degree;
    for (int k = 0; k < s; ++k) v[d][k] = p.m[k] << (31 - k);
    for (int k = s; k < 32; ++k) {
      std::uint32_t x = v[d][k - s] ^ (v[d][k - s] >> s);
      for (int j = 1; j < s; ++j)
        if ((p.a >> (s - 1 - j)) & 1u) x ^= v[d][k - j];
      v[d][k] = x;
    }
  }
  return v;
}

const auto directions = make_directions();

}  // namespace

const char* to_string(Sampler s) {
  switch (s) {
    case Sampler::grid: return "grid";
    case Sampler::sobol: return "sobol";
    case Sampler::lhs: return "lhs";
  }
  return "?";
}

Sampler sampler_from_string(const char* s) {
  if (!std::strcmp(s, "grid")) return Sampler::grid;
  if (!std::strcmp(s, "sobol")) return Sampler::sobol;
  if (!std::strcmp(s, "lhs")) return Sampler::lhs;
  throw std::invalid_argument(fmt::format("sampler must be grid, sobol or lhs, got '{}'", s));
}

std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

Permutation::Permutation(std::uint64_t n, std::uint64_t seed) : n_(n) {
  int bits = 2;
  while (bits < 64 && (std::uint64_t{1} << bits) < n) bits += 2;  // even width for a balanced Feistel
  half_bits_ = static_cast<std::uint64_t>(bits / 2);
  mask_ = (std::uint64_t{1} << half_bits_) - 1;
  for (int r = 0; r < 4; ++r) keys_[r] = mix64(seed * 4 + static_cast<std::uint64_t>(r) + 1);
}

std::uint64_t Permutation::operator()(std::uint64_t i) const {
  std::uint64_t x = i;
  do {  // cycle walking: a bijection on [0, 2^bits) restricted to [0, n)
    std::uint64_t l = x >> half_bits_, r = x & mask_;
    for (const auto k : keys_) {
      const std::uint64_t f = mix64(r ^ k) & mask_;
      const std::uint64_t nl = r;
      r = l ^ f;
      l = nl;
    }
    x = (l << half_bits_) | r;
  } while (x >= n_);
  return x;
}

SamplePoints::SamplePoints(Sampler s, std::array<long, 3> dims, long n, std::uint64_t seed)
    : sampler_(s), dims_(dims), n_(n), seed_(seed),
      perm_{Permutation(static_cast<std::uint64_t>(n > 0 ? n : 1), seed ^ 0x1111),
            Permutation(static_cast<std::uint64_t>(n > 0 ? n : 1), seed ^ 0x2222),
            Permutation(static_cast<std::uint64_t>(n > 0 ? n : 1), seed ^ 0x3333)} {
  if (s == Sampler::grid) {
    for (int d = 0; d < 3; ++d)
      if (dims[d] <= 0) throw std::invalid_argument(fmt::format("grid size in dimension {} must be > 0, got {}", d + 1, dims[d]));
    n_ = dims[0] * dims[1] * dims[2];
  }
  if (n_ <= 0) throw std::invalid_argument(fmt::format("sample count must be > 0, got {}", n_));
  for (int d = 0; d < 3; ++d) shift_[d] = static_cast<std::uint32_t>(mix64(seed * 3 + static_cast<std::uint64_t>(d)) >> 32);
}

std::array<double, 3> SamplePoints::operator()(long i) const {
  std::array<double, 3> u{};
  switch (sampler_) {
    case Sampler::grid: {
      const long idx[3] = {i / (dims_[1] * dims_[2]), (i / dims_[2]) % dims_[1], i % dims_[2]};
      for (int d = 0; d < 3; ++d) u[d] = dims_[d] == 1 ? 0.5 : static_cast<double>(idx[d]) / static_cast<double>(dims_[d] - 1);
      break;
    }
    case Sampler::sobol: {
      for (int d = 0; d < 3; ++d) {
        std::uint32_t x = 0;
        auto k = static_cast<std::uint64_t>(i);
        for (int b = 0; k != 0 && b < 32; ++b, k >>= 1)
          if (k & 1u) x ^= directions[d][b];
        u[d] = static_cast<double>(x ^ shift_[d]) * 0x1p-32;
      }
      break;
    }
    case Sampler::lhs: {
      for (int d = 0; d < 3; ++d) {
        const auto stratum = perm_[d](static_cast<std::uint64_t>(i));
        const double jitter = static_cast<double>(mix64(seed_ ^ (static_cast<std::uint64_t>(i) * 3 + d + 7)) >> 11) * 0x1p-53;
        u[d] = (static_cast<double>(stratum) + jitter) / static_cast<double>(n_);
      }
      break;
    }
  }
  return u;
}

}  // namespace comanip
