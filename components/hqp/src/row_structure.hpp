#pragma once
// Structure of constraint rows (internal to foothold_hqp).

#include <algorithm>
#include <vector>

#include <Eigen/Core>

namespace foothold::hqp::detail {

/// True when every row of A has at most one nonzero entry (selection-like rows: posture and
/// joint-space tasks); column[i] is then the column of row i's entry, -1 for a zero row.
/// Then a_i Z = A(i, column[i]) Z.row(column[i]), exactly the value of the matrix product
/// (its other terms are exact zeros). Scans column by column (contiguous reads): a dense A
/// fails within its first two columns. `column` holds at least rows(A) entries.
template <typename Matrix>
bool single_entry_rows(const Matrix& A, std::vector<int>& column) {
  const Eigen::Index m = A.rows();
  std::fill(column.begin(), column.begin() + m, -1);
  for (Eigen::Index c = 0; c < A.cols(); ++c) {
    for (Eigen::Index i = 0; i < m; ++i) {
      if (A(i, c) == 0.0) continue;
      if (column[i] >= 0) return false;
      column[i] = static_cast<int>(c);
    }
  }
  return true;
}

/// out = A Z for rows found single-entry by single_entry_rows (`column` its result): row i
/// is A(i, column[i]) Z.row(column[i]), the product's exact value, without the m x n x r
/// product. `out` is m x cols(Z) (a transposed view for callers that store (A Z)^T).
template <typename MatrixA, typename ZBlock, typename Out>
void gather_single_entry_rows(const MatrixA& A, const std::vector<int>& column, const ZBlock& Z,
                              Out&& out) {
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    const int c = column[static_cast<std::size_t>(i)];
    if (c < 0) {
      out.row(i).setZero();
    } else {
      out.row(i) = A(i, c) * Z.row(c);
    }
  }
}

}  // namespace foothold::hqp::detail
