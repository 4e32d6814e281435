#pragma once
// Householder reflector kernels (internal to foothold_hqp).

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
/// 2 rows(Z) sum_j (r - j) multiply-adds, a little more than the compact WY form's two matrix
/// products, but without their per-call cost at these sizes. Z is n x r (column-major,
/// columns `stride` apart); reflector j's essential part starts at
/// reflectors + j * reflector_stride + j + 1; `w` holds n doubles. Defined in reflectors.cpp,
/// with an AVX2/FMA clone.
void apply_reflectors_on_the_right_unblocked(double* Z, Eigen::Index n, Eigen::Index r,
                                             Eigen::Index stride, const double* reflectors,
                                             Eigen::Index reflector_stride, const double* tau,
                                             Eigen::Index k, double* w);

/// Z <- Z H_0 H_1 ... H_{k-1}, H_j = I - tau_j v_j v_j^T acting on coordinates j..r-1 of Z's
/// r columns, v_j = [1; essential_j] with the essential parts stored below the diagonal of
/// `reflectors` (r x k, as left by an in-place Householder QR), k = tau.size(). `work` holds
/// rows(Z) doubles. (The compact WY form, two matrix products, cost more here at these sizes,
/// identity Z included: README, "Round 6".)
template <typename ZBlock, typename RBlock, typename TauVector>
void apply_reflectors_on_the_right(ZBlock&& Z, const RBlock& reflectors, const TauVector& tau,
                                   double* work) {
  if (tau.size() == 0) return;
  apply_reflectors_on_the_right_unblocked(&Z.coeffRef(0, 0), Z.rows(), Z.cols(), Z.outerStride(),
                                          reflectors.data(), reflectors.outerStride(), tau.data(),
                                          tau.size(), work);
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
