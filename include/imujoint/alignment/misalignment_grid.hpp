#pragma once
/// \file
/// The machinery of MisalignmentSearch::bruteForce (internal): the paper's grid
/// (angle 0-5° by 0.05°, axis components -1..1 by 0.05, eqs. 11-14) evaluated
/// as the quartic of misalignment_criterion.hpp, in chunks of axes per worker
/// thread, with a first-minimum rule that makes the result independent of the
/// number of threads.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "imujoint/alignment/misalignment_criterion.hpp"
#include "imujoint/core/types.hpp"

namespace imujoint::detail {

template <class Scalar>
struct MisalignmentGrid {
  static constexpr std::size_t kChunk = 1024;  // cube indices per work item
  static constexpr std::uint64_t kNone = std::numeric_limits<std::uint64_t>::max();

  struct Best {
    Scalar value = std::numeric_limits<Scalar>::infinity();
    std::uint64_t index = kNone;
  };
  /// Lexicographic (value, index): the earlier candidate wins a tie.
  static bool better(const Best& x, const Best& y) {
    return x.value < y.value || (x.value == y.value && x.index < y.index);
  }

  /// Everything a worker needs, fixed for one call.
  struct Grid {
    std::size_t cube = 0;       // n³ axis points, including the zero axis
    std::uint64_t axes = 0;     // n³ − 1
    std::uint64_t center = 0;   // cube index of the zero axis
    std::uint64_t n = 0, half = 0;
    std::vector<Scalar> powers;  // per angle k: c⁴, c³s, c²s², cs³, s⁴
    std::array<std::vector<Scalar>, 5> coef;
    const std::array<std::vector<std::array<int, 3>>, 5>* exponents = nullptr;
    Eigen::Vector3d component(std::uint64_t cubeIndex) const {
      const auto x = static_cast<double>(cubeIndex / (n * n)), y = static_cast<double>((cubeIndex / n) % n),
                 z = static_cast<double>(cubeIndex % n), h = static_cast<double>(half);
      return Eigen::Vector3d((x - h) / h, (y - h) / h, (z - h) / h);  // exact grid values, (i − half)·step
    }
  };

  /// Per-thread buffers and best candidate. Its work loop allocates nothing and never throws.
  struct Worker {
    Best best;
    std::uint64_t evaluated = 0;
    std::vector<Scalar> ux, uy, uz, h1, h2, h3, h4, j;
    std::vector<std::uint64_t> axisIndex;
    void allocate() {
      for (auto* v : {&ux, &uy, &uz, &h1, &h2, &h3, &h4, &j}) v->resize(kChunk);
      axisIndex.resize(kChunk);
    }

    void process(const Grid& g, std::size_t begin, std::size_t end) {
      // Unit axes of this chunk (the zero axis skipped), their global axis indices.
      std::size_t m = 0;
      for (std::size_t c = begin; c < end; ++c) {
        if (c == g.center) continue;
        const Eigen::Vector3d v = g.component(c);
        const double norm = v.norm();
        ux[m] = static_cast<Scalar>(v.x() / norm);
        uy[m] = static_cast<Scalar>(v.y() / norm);
        uz[m] = static_cast<Scalar>(v.z() / norm);
        axisIndex[m] = c > g.center ? c - 1 : c;
        ++m;
      }
      // h_p(u) for p = 1..4 (h_0 is a constant).
      std::vector<Scalar>* hp[5] = {nullptr, &h1, &h2, &h3, &h4};
      for (std::size_t p = 1; p <= 4; ++p) {
        Scalar* out = hp[p]->data();
        for (std::size_t i = 0; i < m; ++i) out[i] = Scalar(0);
        const auto& ex = (*g.exponents)[p];
        for (std::size_t t = 0; t < ex.size(); ++t) {
          const Scalar cf = g.coef[p][t];
          const int e0 = ex[t][0], e1 = ex[t][1], e2 = ex[t][2];
          const Scalar* x = ux.data();
          const Scalar* y = uy.data();
          const Scalar* z = uz.data();
          for (std::size_t i = 0; i < m; ++i) out[i] += cf * ipow(x[i], e0) * ipow(y[i], e1) * ipow(z[i], e2);
        }
      }
      const Scalar h0 = g.coef[0][0];
      const std::size_t angles = g.powers.size() / 5;
      const Scalar* a1 = h1.data();
      const Scalar* a2 = h2.data();
      const Scalar* a3 = h3.data();
      const Scalar* a4 = h4.data();
      Scalar* jj = j.data();
      for (std::size_t k = 0; k < angles; ++k) {
        const Scalar* pw = &g.powers[5 * k];
        const Scalar c0 = pw[0] * h0, p1 = pw[1], p2 = pw[2], p3 = pw[3], p4 = pw[4];
        Scalar lowest = std::numeric_limits<Scalar>::infinity();
        for (std::size_t i = 0; i < m; ++i) {
          const Scalar v = c0 + p1 * a1[i] + p2 * a2[i] + p3 * a3[i] + p4 * a4[i];
          jj[i] = v;
          lowest = v < lowest ? v : lowest;
        }
        if (lowest <= best.value) {
          for (std::size_t i = 0; i < m; ++i)
            if (jj[i] == lowest) {
              const Best candidate{lowest, static_cast<std::uint64_t>(k) * g.axes + axisIndex[i]};
              if (better(candidate, best)) best = candidate;
              break;
            }
        }
      }
      evaluated += static_cast<std::uint64_t>(m) * angles;
    }

    static Scalar ipow(Scalar x, int e) {
      Scalar r = Scalar(1);
      for (int i = 0; i < e; ++i) r *= x;
      return r;
    }
  };
};

}  // namespace imujoint::detail
