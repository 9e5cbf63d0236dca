/* ----------------------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Standard errors of the mean of a correlated series (flow_statistics.h).
------------------------------------------------------------------------- */

#include "flow_statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace LAMMPS_NS {
namespace FlowStatistics {

  namespace {
    const double NaN = std::numeric_limits<double>::quiet_NaN();

    // 99 % quantile of chi^2 with k degrees of freedom (Wilson-Hilferty;
    // within 1 % of the exact value for k >= 1, ample for a threshold)
    double chi2_quantile_99(int k)
    {
      const double z = 2.326347874;
      const double a = 2.0 / (9.0 * k);
      const double b = 1.0 - a + z * std::sqrt(a);
      return k * b * b * b;
    }
  }    // namespace

  MeanError autocorrelation_window(const std::vector<double> &x, double c)
  {
    const int n = static_cast<int>(x.size());
    if (n < 4) return {NaN, NaN, "fewer than 4 samples"};
    double mean = 0.0;
    for (double v : x) mean += v;
    mean /= n;
    std::vector<double> d(x.size());
    for (int i = 0; i < n; ++i) d[i] = x[i] - mean;
    auto cov = [&](int t) {
      double s = 0.0;
      for (int i = 0; i + t < n; ++i) s += d[i] * d[i + t];
      return s / n;
    };
    const double c0 = cov(0);
    if (c0 <= 0.0) return {0.0, 1.0, ""};    // constant: no fluctuation, no error
    double tau = 1.0;
    for (int t = 1; t < n / 2; ++t) {
      tau += 2.0 * cov(t) / c0;
      if (t >= c * tau) {
        if (tau < 1.0 / n) tau = 1.0 / n;
        return {std::sqrt(c0 * tau / n), tau, ""};
      }
    }
    return {NaN, NaN, "the correlation time is not resolved (no window below half the series)"};
  }

  MeanError automated_blocking(const std::vector<double> &x)
  {
    int d = 0;
    while ((size_t{1} << (d + 1)) <= x.size()) ++d;
    if (d < 4) return {NaN, NaN, "fewer than 16 samples"};
    const size_t n0 = size_t{1} << d;
    std::vector<double> y(x.end() - n0, x.end());
    std::vector<double> s(d), gamma(d);
    double mean = 0.0;
    for (double v : y) mean += v;
    mean /= n0;
    for (int k = 0; k < d; ++k) {
      const size_t n = y.size();
      double var = 0.0, g = 0.0;
      for (size_t i = 0; i < n; ++i) var += (y[i] - mean) * (y[i] - mean);
      for (size_t i = 0; i + 1 < n; ++i) g += (y[i] - mean) * (y[i + 1] - mean);
      s[k] = var / n;
      gamma[k] = g / n;
      for (size_t i = 0; i < n / 2; ++i) y[i] = 0.5 * (y[2 * i] + y[2 * i + 1]);
      y.resize(n / 2);
    }
    if (s[0] <= 0.0) return {0.0, 1.0, ""};
    // M_j = sum_{k >= j} n_k (gamma_k / s_k)^2, n_k = 2^(d-k)
    std::vector<double> M(d + 1, 0.0);
    for (int k = d - 1; k >= 0; --k) {
      const double r = s[k] > 0.0 ? gamma[k] / s[k] : 0.0;
      M[k] = M[k + 1] + std::ldexp(r * r, d - k);
    }
    for (int k = 0; k < d; ++k) {
      if (M[k] < chi2_quantile_99(d - k)) {
        if (d - k < 2) break;    // a level of fewer than 4 blocks: not resolved
        const double nk = std::ldexp(1.0, d - k);
        const double var_mean = s[k] / nk;
        return {std::sqrt(var_mean), var_mean * n0 / s[0], ""};
      }
    }
    return {NaN, NaN, "no blocking level passes the test (the series is too short)"};
  }

  namespace {
    // the nb means of the last nb * floor(n/nb) samples, their overall mean
    // and the samples' variance c0; false if there are fewer samples than batches
    bool batches_of(const std::vector<double> &x, int nb, std::vector<double> &m, double &mean,
                    double &c0, size_t &used)
    {
      const size_t len = nb > 1 ? x.size() / nb : 0;
      if (len < 1) return false;
      used = len * nb;
      const size_t first = x.size() - used;
      m.assign(nb, 0.0);
      mean = c0 = 0.0;
      for (size_t i = first; i < x.size(); ++i) mean += x[i];
      mean /= static_cast<double>(used);
      for (size_t i = first; i < x.size(); ++i) {
        m[(i - first) / len] += x[i] / len;
        c0 += (x[i] - mean) * (x[i] - mean);
      }
      c0 /= static_cast<double>(used);
      return true;
    }
  }    // namespace

  MeanError batch_means(const std::vector<double> &x, int nb)
  {
    std::vector<double> m;
    double mean, c0;
    size_t used;
    if (!batches_of(x, nb, m, mean, c0, used)) return {NaN, NaN, "fewer samples than batches"};
    double var = 0.0;
    for (double v : m) var += (v - mean) * (v - mean);
    const double var_mean = var / (nb - 1) / nb;
    if (c0 <= 0.0) return {0.0, 1.0, ""};
    return {std::sqrt(var_mean), var_mean * static_cast<double>(used) / c0, ""};
  }

  double batch_lag1_correlation(const std::vector<double> &x, int nb)
  {
    std::vector<double> m;
    double mean, c0;
    size_t used;
    if (!batches_of(x, nb, m, mean, c0, used)) return NaN;
    double bm = 0.0;
    for (double v : m) bm += v;
    bm /= nb;
    double s0 = 0.0, s1 = 0.0;
    for (int b = 0; b < nb; ++b) s0 += (m[b] - bm) * (m[b] - bm);
    for (int b = 0; b + 1 < nb; ++b) s1 += (m[b] - bm) * (m[b + 1] - bm);
    return s0 > 0.0 ? s1 / s0 : 0.0;
  }

  MeanError ar1_batch_means(const std::vector<double> &x, int nb)
  {
    const MeanError plain = batch_means(x, nb);
    if (!std::isfinite(plain.err)) return plain;
    const double rho = std::min(std::max(batch_lag1_correlation(x, nb), 0.0), AR1_RHO_MAX);
    const double factor = (1.0 + rho) / (1.0 - rho);
    return {plain.err * std::sqrt(factor), plain.tau * factor, ""};
  }

}    // namespace FlowStatistics
}    // namespace LAMMPS_NS
