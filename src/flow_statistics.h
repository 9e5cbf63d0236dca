/* -*- c++ -*- ----------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Standard errors of the mean of a correlated series (equally spaced
   samples), used by fix flow/control.  Pure functions, no LAMMPS state.
------------------------------------------------------------------------- */

#ifndef LMP_COHESIVE_FLOW_STATISTICS_H
#define LMP_COHESIVE_FLOW_STATISTICS_H

#include <string>
#include <vector>

namespace LAMMPS_NS {
namespace FlowStatistics {

  struct MeanError {
    double err;         // standard error of the mean (NaN: not available)
    double tau;         // integrated autocorrelation time in samples (err^2 = var tau / n)
    std::string why;    // set when err is NaN
  };

  // Sokal's automatic window: tau = 1 + 2 sum_{t=1}^{W} rho(t), W the
  // smallest lag with W >= c tau(W); not available if W would reach n/2
  MeanError autocorrelation_window(const std::vector<double> &x, double c);

  // Automated blocking (Jonsson, Phys. Rev. E 98, 043304, 2018): the series
  // is halved by averaging pairs until the statistic M_j of the remaining
  // levels' lag-1 autocorrelations falls below the 99 % quantile of
  // chi^2 with (levels left) degrees of freedom; the error is that of the
  // block means at that level.  Uses the last 2^d samples (d maximal).
  MeanError automated_blocking(const std::vector<double> &x);
  // Batch means: the last nb * floor(n/nb) samples in nb consecutive batches;
  // the error from the unbiased variance of the batch means.  Long batches
  // keep the slow modes that the two estimators above cut off in a short
  // series (the solid fraction's, docs/reproduction.md)
  MeanError batch_means(const std::vector<double> &x, int nb);

  // lag-1 correlation of the nb batch means (as batch_means; NaN if there are
  // fewer samples than batches)
  double batch_lag1_correlation(const std::vector<double> &x, int nb);

  // Batch means corrected for the correlation of neighbouring batches: a slow
  // mode that one batch does not outlast makes the batch means an AR(1)
  // series of lag-1 correlation rho, whose mean has the variance
  // s_b^2/nb (1 + rho)/(1 - rho) (nb >> 1).  rho is clipped to
  // [0, AR1_RHO_MAX]: a negative estimate of 8 batch means is noise, and the
  // cap keeps one unlucky estimate from inflating the error without bound.
  constexpr double AR1_RHO_MAX = 0.9;
  MeanError ar1_batch_means(const std::vector<double> &x, int nb);

}    // namespace FlowStatistics
}    // namespace LAMMPS_NS

#endif
