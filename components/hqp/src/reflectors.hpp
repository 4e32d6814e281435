#pragma once
// Blocked application of Householder reflectors (internal to foothold_hqp).

#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace foothold::hqp::detail {

/// Step `k` of an in-place Householder QR of M (rows x cols, the pivot column already swapped
/// into column k): makes the reflector of M(k:, k), leaves R(k, k) on the diagonal and its
/// essential part below it in tau(k) form, and applies it to the columns right of k.
/// `work` holds at least cols - k - 1 doubles.
template <typename MBlock, typename TauVector>
void householder_step(MBlock&& M, Eigen::Index k, TauVector& tau, double* work) {
  const Eigen::Index rows = M.rows(), cols = M.cols();
  double beta;
  M.col(k).tail(rows - k).makeHouseholderInPlace(tau(k), beta);
  M(k, k) = beta;
  if (k + 1 < cols)
    M.block(k, k + 1, rows - k, cols - k - 1)
        .applyHouseholderOnTheLeft(M.col(k).tail(rows - k - 1), tau(k), work);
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
