#pragma once
// A sweep row's peaks and convergence time, taken from every accepted step
// (monitor_step, integrate/explicit_rk.hpp), against output grids of the same run
// (an explicit method's output grid does not move its steps): the shared checks of
// roa_test.cpp's StepPeaksTest (the reduced loop) and roa_narm_test.cpp's
// NArmStepPeaks (N arms). Each test computes its GridPeaks by its own route.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "comanip/analysis/roa.hpp"

namespace comanip::testing {

/// The largest force error and speed at a grid's samples, and its last sample outside the band.
struct GridPeaks {
  double df = 0, speed = 0, last_out = 0;
};

/// Checks rows against a coarse and a fine grid of their runs and keeps the worst gaps.
struct GridPeaksCheck {
  double fine_tol;  ///< how far below the fine grid's a peak may be (relative; measured, not derived)
  double short_coarse = 0, short_fine = 0, over = 0, conv_gap = 0;
  int compared = 0, converged = 0;

  /// r's peaks at least coarse's (to rounding), at most fine_tol below fine's and 1e-3 above
  /// it; a converged row's t_converge within one fine interval dt_fine after fine's last
  /// sample outside (not before it: no excursion out of the band the grid sees is missed
  /// between a step's scan points).
  void check(const RoaRow& r, const GridPeaks& coarse, const GridPeaks& fine, double dt_fine) {
    ++compared;
    short_coarse = std::max({short_coarse, (coarse.df - r.peak_df) / coarse.df,
                             (coarse.speed - r.peak_speed) / coarse.speed});
    short_fine = std::max({short_fine, (fine.df - r.peak_df) / fine.df, (fine.speed - r.peak_speed) / fine.speed});
    over = std::max({over, (r.peak_df - fine.df) / fine.df, (r.peak_speed - fine.speed) / fine.speed});
    EXPECT_GE(r.peak_df, coarse.df * (1 - 1e-12)) << r.index;
    EXPECT_GE(r.peak_speed, coarse.speed * (1 - 1e-12)) << r.index;
    EXPECT_GE(r.peak_df, fine.df * (1 - fine_tol)) << r.index;
    EXPECT_GE(r.peak_speed, fine.speed * (1 - fine_tol)) << r.index;
    EXPECT_LE(r.peak_df, fine.df * (1 + 1e-3)) << r.index;
    EXPECT_LE(r.peak_speed, fine.speed * (1 + 1e-3)) << r.index;
    if (r.fate != Fate::converged) return;
    ++converged;
    const double gap = r.t_converge - fine.last_out;  // in (0, dt_fine] unless the steps missed an excursion
    conv_gap = std::max(conv_gap, gap);
    EXPECT_GT(gap, 0) << r.index << ": an excursion out of the band between a step's scan points";
    EXPECT_LE(gap, dt_fine + 1e-9) << r.index;
  }

  void print() const {
    std::printf("%d rows: peaks short of the coarse grid by <= %.3g, of the fine grid by <= %.3g relative, above it "
                "by <= %.3g; %d converged, t_converge - the fine grid's last sample outside <= %.3g s\n",
                compared, short_coarse, short_fine, over, converged, conv_gap);
  }
};

}  // namespace comanip::testing
