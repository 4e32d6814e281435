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

}  // namespace foothold::hqp::detail
