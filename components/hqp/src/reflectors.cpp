#include "reflectors.hpp"

namespace foothold::hqp::detail {

// The kernels' loops compile to SSE2 in a default x86-64 build; the clone for x86-64-v3
// (AVX2, FMA) does four doubles per instruction and fuses the multiply-adds. glibc's ifunc
// resolver picks one when the library is loaded, so the binary runs on any x86-64.
// (`omp simd` needs -fopenmp-simd: vectorised reductions, no OpenMP runtime.)
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define FOOTHOLD_HQP_KERNEL __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define FOOTHOLD_HQP_KERNEL
#endif

FOOTHOLD_HQP_KERNEL
void apply_householder_to_columns(const double* __restrict v, Eigen::Index length, double tau,
                                  double* column, Eigen::Index stride, Eigen::Index count) {
  if (tau == 0.0 || count <= 0) return;
  Eigen::Index c = 0;
  for (; c + 4 <= count; c += 4) {
    double* __restrict c0 = column + c * stride;
    double* __restrict c1 = c0 + stride;
    double* __restrict c2 = c1 + stride;
    double* __restrict c3 = c2 + stride;
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
#pragma omp simd reduction(+ : s0, s1, s2, s3)
    for (Eigen::Index i = 0; i < length; ++i) {
      s0 += c0[i + 1] * v[i];
      s1 += c1[i + 1] * v[i];
      s2 += c2[i + 1] * v[i];
      s3 += c3[i + 1] * v[i];
    }
    s0 = tau * (c0[0] + s0);
    s1 = tau * (c1[0] + s1);
    s2 = tau * (c2[0] + s2);
    s3 = tau * (c3[0] + s3);
    c0[0] -= s0;
    c1[0] -= s1;
    c2[0] -= s2;
    c3[0] -= s3;
#pragma omp simd
    for (Eigen::Index i = 0; i < length; ++i) {
      c0[i + 1] -= s0 * v[i];
      c1[i + 1] -= s1 * v[i];
      c2[i + 1] -= s2 * v[i];
      c3[i + 1] -= s3 * v[i];
    }
  }
  for (; c < count; ++c) {
    double* __restrict col = column + c * stride;
    double s = 0.0;
#pragma omp simd reduction(+ : s)
    for (Eigen::Index i = 0; i < length; ++i) s += col[i + 1] * v[i];
    s = tau * (col[0] + s);
    col[0] -= s;
#pragma omp simd
    for (Eigen::Index i = 0; i < length; ++i) col[i + 1] -= s * v[i];
  }
}

FOOTHOLD_HQP_KERNEL
void apply_reflectors_on_the_right_unblocked(double* Z, Eigen::Index n, Eigen::Index r,
                                             Eigen::Index stride, const double* reflectors,
                                             Eigen::Index reflector_stride, const double* tau,
                                             Eigen::Index k, double* __restrict w) {
  for (Eigen::Index j = 0; j < k; ++j) {
    const double t = tau[j];
    if (t == 0.0) continue;
    const double* v = reflectors + j * reflector_stride + j;  // v[0] is implicit 1
    double* __restrict z0 = Z + j * stride;
    for (Eigen::Index i = 0; i < n; ++i) w[i] = z0[i];
    Eigen::Index c = j + 1;
    for (; c + 4 <= r; c += 4) {
      const double* __restrict a = z0 + (c - j) * stride;
      const double* __restrict b = a + stride;
      const double* __restrict d = b + stride;
      const double* __restrict e = d + stride;
      const double va = v[c - j], vb = v[c - j + 1], vd = v[c - j + 2], ve = v[c - j + 3];
#pragma omp simd
      for (Eigen::Index i = 0; i < n; ++i) w[i] += va * a[i] + vb * b[i] + vd * d[i] + ve * e[i];
    }
    for (; c < r; ++c) {
      const double* __restrict a = z0 + (c - j) * stride;
      const double va = v[c - j];
#pragma omp simd
      for (Eigen::Index i = 0; i < n; ++i) w[i] += va * a[i];
    }
#pragma omp simd
    for (Eigen::Index i = 0; i < n; ++i) z0[i] -= t * w[i];
    c = j + 1;
    for (; c + 4 <= r; c += 4) {
      double* __restrict a = z0 + (c - j) * stride;
      double* __restrict b = a + stride;
      double* __restrict d = b + stride;
      double* __restrict e = d + stride;
      const double ta = t * v[c - j], tb = t * v[c - j + 1], td = t * v[c - j + 2],
                   te = t * v[c - j + 3];
#pragma omp simd
      for (Eigen::Index i = 0; i < n; ++i) {
        a[i] -= ta * w[i];
        b[i] -= tb * w[i];
        d[i] -= td * w[i];
        e[i] -= te * w[i];
      }
    }
    for (; c < r; ++c) {
      double* __restrict a = z0 + (c - j) * stride;
      const double ta = t * v[c - j];
#pragma omp simd
      for (Eigen::Index i = 0; i < n; ++i) a[i] -= ta * w[i];
    }
  }
}

}  // namespace foothold::hqp::detail
