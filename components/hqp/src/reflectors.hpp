#pragma once
// Blocked application of Householder reflectors (internal to foothold_hqp).

#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace foothold::hqp::detail {

/// Applies H = I - tau v v^T, v = [1; v_essential] (length + 1 entries), to `count` columns
/// of length + 1 contiguous entries, the first at `column`, the next ones `stride` apart.
/// Four columns per pass: v is loaded once for four dot products, then once for four axpys,
/// over contiguous memory. At these sizes (tens of rows) Eigen's applyHouseholderOnTheLeft
/// costs several times more instructions: its matrix-vector and outer products pay their
/// dispatch, alignment peeling and blocking on every step. Defined in reflectors.cpp, with an
/// AVX2/FMA clone chosen at load time where the CPU has them.
void apply_householder_to_columns(const double* v_essential, Eigen::Index length, double tau,
                                  double* column, Eigen::Index stride, Eigen::Index count);

/// Applies H_k = I - tau v v^T, v = [1; M(k+1:rows, k)] (the reflector that step k of an
/// in-place Householder QR left in column k), to rows k..rows-1 of M's columns first..last-1.
/// M must be column-major with unit inner stride.
template <typename MBlock>
void apply_reflector_to_columns(MBlock& M, Eigen::Index k, Eigen::Index rows,
                                Eigen::Index first, Eigen::Index last, double tau) {
  if (first >= last) return;
  apply_householder_to_columns(&M.coeffRef(k + 1, k), rows - k - 1, tau, &M.coeffRef(k, first),
                               M.outerStride(), last - first);
}

/// Step `k` of an in-place Householder QR of M (rows x cols, the pivot column already swapped
/// into column k): makes the reflector of M(k:, k), leaves R(k, k) on the diagonal and its
/// essential part below it in tau(k) form, and applies it to the columns right of k.
template <typename MBlock, typename TauVector>
void householder_step(MBlock&& M, Eigen::Index k, TauVector& tau) {
  const Eigen::Index rows = M.rows(), cols = M.cols();
  double beta;
  M.col(k).tail(rows - k).makeHouseholderInPlace(tau(k), beta);
  M(k, k) = beta;
  apply_reflector_to_columns(M, k, rows, k + 1, cols, tau(k));
}

/// Z <- Z H_0 H_1 ... H_{k-1}, the reflectors as in apply_reflectors_on_the_right below, one
/// at a time: w = Z(:, j:) v_j, then Z(:, j:) -= tau_j w v_j^T, both as axpys over Z's contiguous
/// columns, four columns per pass (no reductions: `omp simd` only asserts no aliasing). About
/// 2 rows(Z) sum_j (r - j) multiply-adds, a little more than the blocked form, but without
/// the small-matrix products' per-call cost. `w` holds rows(Z) doubles.
template <typename ZBlock, typename RBlock, typename TauVector>
void apply_reflectors_on_the_right_unblocked(ZBlock&& Z, const RBlock& reflectors,
                                             const TauVector& tau, Eigen::Index k,
                                             double* __restrict w) {
  const Eigen::Index n = Z.rows(), r = Z.cols();
  const Eigen::Index stride = Z.outerStride();
  for (Eigen::Index j = 0; j < k; ++j) {
    const double t = tau(j);
    if (t == 0.0) continue;
    const double* v = &reflectors.coeffRef(j, j);  // v(0) is implicit 1
    double* __restrict z0 = &Z.coeffRef(0, j);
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

/// Z <- Z H_0 H_1 ... H_{k-1}, H_j = I - tau_j v_j v_j^T acting on
/// coordinates j..r-1 of Z's r columns, v_j = [1; essential_j] with the
/// essential parts stored below the diagonal of `reflectors` (r x k, as left
/// by an in-place Householder QR). Uses the compact WY form
/// H_0 .. H_{k-1} = I - V T V^T so that the work is two matrix products
/// instead of k rank-one updates. V (r x k), T (k x k) and ZV (rows(Z) x k)
/// are caller-provided scratch storage (all three overwritten); nothing is
/// allocated.
/// With z_is_identity, Z must be the identity and Z V = V is not computed.
/// The first skip_columns columns of the result are not formed (callers
/// that drop them).
/// A dense Z without skipped columns goes through the unblocked kernel above: at these sizes
/// (tens of columns) it costs fewer instructions than the two small matrix products (README,
/// "Round 5"); the identity keeps the blocked form, where Z V = V is free and Eigen's product
/// of the rest beat an axpy kernel (1.21 M against 1.195 M per warm walking-sized solve).
template <typename ZBlock, typename RBlock, typename TauVector>
void apply_reflectors_on_the_right(ZBlock&& Z, const RBlock& reflectors,
                                   const TauVector& tau,
                                   Eigen::Ref<Eigen::MatrixXd> V,
                                   Eigen::Ref<Eigen::MatrixXd> T,
                                   Eigen::Ref<Eigen::MatrixXd> ZV,
                                   bool z_is_identity = false,
                                   Eigen::Index skip_columns = 0) {
  const Eigen::Index r = Z.cols();
  const Eigen::Index k = V.cols();
  if (k == 0) return;
  if (!z_is_identity && skip_columns == 0) {
    apply_reflectors_on_the_right_unblocked(Z, reflectors, tau, k, ZV.data());
    return;
  }
  for (Eigen::Index j = 0; j < k; ++j) {
    V.col(j).head(j).setZero();
    V(j, j) = 1.0;
    V.col(j).tail(r - j - 1) = reflectors.col(j).tail(r - j - 1);
  }
  // T(0:j, j) = -tau_j T(0:j, 0:j) V(:, 0:j)^T v_j, T(j, j) = tau_j; the
  // triangular product in place, row by row from the top.
  for (Eigen::Index j = 0; j < k; ++j) {
    T(j, j) = tau(j);
    if (j == 0) continue;
    auto t = T.col(j).head(j);
    t.noalias() = V.leftCols(j).bottomRows(r - j).transpose() *
                  V.col(j).tail(r - j);
    t *= -tau(j);
    for (Eigen::Index i = 0; i < j; ++i) {
      t(i) = T.row(i).segment(i, j - i).dot(t.segment(i, j - i));
    }
  }
  if (z_is_identity) {
    ZV = V;
  } else {
    ZV.noalias() = Z * V;
  }
  // Z_kept -= ZV (V_kept T^T)^T, V_kept = the rows of V for the kept columns:
  // V_kept T^T costs k^2 (r - skip) / 2, never more than ZV T (rows(Z) k^2 / 2).
  // In place in V (ZV no longer reads it), column i from column i onwards,
  // left to right: T^T is lower triangular.
  auto V_kept = V.bottomRows(r - skip_columns);
  for (Eigen::Index i = 0; i < k; ++i) {
    V_kept.col(i) *= T(i, i);
    if (i + 1 < k) {
      V_kept.col(i).noalias() +=
          V_kept.rightCols(k - i - 1) * T.row(i).tail(k - i - 1).transpose();
    }
  }
  Z.rightCols(r - skip_columns).noalias() -= ZV * V_kept.transpose();
}

/// After Householder step k of a column-pivoted QR of the first `rows` rows of M, the
/// squared norms of the remaining columns k+1 .. cols-1 below row k: downdated by M(k, c)^2
/// (LAPACK xLAQP2), and recomputed exactly once cancellation could make the downdate lose
/// half the digits (below sqrt(eps) of the last exact value), so rank decisions near the
/// tolerance always see exact norms.
template <typename MBlock, typename NormVector>
void downdate_column_norms(const MBlock& M, Eigen::Index k, Eigen::Index rows, Eigen::Index cols,
                           NormVector& partial2, NormVector& exact2) {
  const double recompute = std::sqrt(std::numeric_limits<double>::epsilon());
  for (Eigen::Index c = k + 1; c < cols; ++c) {
    const double left = partial2(c) - M(k, c) * M(k, c);
    if (left <= recompute * exact2(c)) {
      partial2(c) = exact2(c) = M.col(c).tail(rows - k - 1).squaredNorm();
    } else {
      partial2(c) = left;
    }
  }
}

}  // namespace foothold::hqp::detail
