#include "foothold/hqp/hcod.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "foothold/hqp/cascade.hpp"
#include "test_support.hpp"

namespace foothold::hqp {
namespace {

using test::kInfinity;
using test::make_level;
using test::values;

// Lexicographic comparison of the per-level violation norms of the HCOD (a)
// and the cascade (b). Empty when they agree to `tolerance` (relative to
// max(1, norm)) on every level. The cascade's regularised level QPs are
// accurate to about 1e-7 only, so one exception is accepted and counted in
// `cascade_less_accurate`: at the first level that differs the HCOD is
// better (lower) by at most `slack`, and the remaining levels (a slightly
// different problem then) still agree to `slack`.
// With the problem given, "better" is also read row by row: a level's optimal violation
// vector is unique, and a satisfied row that the cascade violates by eps changes the
// level's norm by only eps^2 / (2 norm), invisible in the norms (seed 2024, trial 248: two
// level-1 rows at 1.1e-8 and 4.5e-8, level 3 then 4.5e-8 lower). The HCOD is better there
// when no row of the level is more violated by it than by the cascade and one row is less,
// both beyond 1e-12 * max(1, |a_i| |x|) (a row value's round-off is a few eps |a_i| |x|).
double row_violation(const HqpLevel& level, int i, const Eigen::VectorXd& x) {
  const double value = level.A.row(i).dot(x);
  return std::max({level.lower(i) - value, value - level.upper(i), 0.0});
}

bool fewer_row_violations(const HqpLevel& level, const Eigen::VectorXd& xa,
                          const Eigen::VectorXd& xb) {
  bool less = false;
  for (int i = 0; i < level.A.rows(); ++i) {
    const double margin =
        1e-12 * std::max(1.0, level.A.row(i).norm() * std::max(xa.norm(), xb.norm()));
    const double va = row_violation(level, i, xa), vb = row_violation(level, i, xb);
    if (va > vb + margin) return false;
    less = less || va < vb - margin;
  }
  return less;
}

// The norm comparison; from level `rows_better` on (the first level that the row test found
// better, -1: none) the levels may differ by `slack` as after a better norm.
std::string compare_norms(const HqpSolution& a, const HqpSolution& b, double tolerance,
                          double slack, int rows_better, bool& relaxed) {
  if (a.levels.size() != b.levels.size()) return "level counts differ";
  relaxed = false;
  for (std::size_t k = 0; k < a.levels.size(); ++k) {
    const double va = a.levels[k].violation_norm;
    const double vb = b.levels[k].violation_norm;
    const double scale = std::max(1.0, std::max(va, vb));
    const double diff = std::abs(va - vb);
    bool ok = diff <= tolerance * scale;
    // Strictly better than the cascade beyond its round-off (>= 1e-9) on a
    // higher level: the lower levels solve a slightly different problem.
    const bool better = (va < vb && diff > 1e-9 * scale) || static_cast<int>(k) == rows_better;
    if (!relaxed && better && diff <= slack * scale) {
      relaxed = true;  // the HCOD is lexicographically better here
      ok = true;
    } else if (!ok && relaxed && diff <= slack * scale) {
      ok = true;
    }
    if (!ok) {
      std::ostringstream out;
      out.precision(17);
      out << "level " << k << ": hcod " << va << " vs cascade " << vb
          << " (all levels:";
      for (std::size_t q = 0; q < a.levels.size(); ++q) {
        out << " " << a.levels[q].violation_norm << "/"
            << b.levels[q].violation_norm;
      }
      out << ")";
      return out.str();
    }
  }
  return {};
}

std::string compare_levels(const HqpSolution& a, const HqpSolution& b,
                           double tolerance, double slack = 0.0,
                           int* cascade_less_accurate = nullptr,
                           const HqpProblem* problem = nullptr) {
  bool relaxed = false;
  std::string result = compare_norms(a, b, tolerance, slack, -1, relaxed);
  if (!result.empty() && problem) {
    for (std::size_t k = 0; k < problem->levels.size(); ++k) {
      if (!fewer_row_violations(problem->levels[k], a.x, b.x)) continue;
      if (compare_norms(a, b, tolerance, slack, static_cast<int>(k), relaxed).empty()) {
        result.clear();
      }
      break;
    }
  }
  if (result.empty() && relaxed && cascade_less_accurate) ++*cascade_less_accurate;
  return result;
}

// Damping as in the cascade (Cascade.DampingShortensTheStepButKeepsHigher
// Levels): min (x0 + x1 - 3)^2 + (x1 - 0)^2 with x0 = 1 held by level 0.
TEST(Hcod, DampingShortensTheStepButKeepsHigherLevels) {
  HqpProblem problem;
  problem.num_variables = 2;
  problem.levels.push_back(
      make_level(Eigen::RowVector2d{1, 0}, values({1}), values({1})));
  problem.levels.push_back(
      make_level(Eigen::RowVector2d{1, 1}, values({3}), values({3})));
  problem.levels[1].damping = 1.0;
  HcodSolver solver;
  HqpSolution solution;
  solver.solve(problem, solution);
  ASSERT_EQ(solution.status, HqpStatus::optimal) << solution.message;
  EXPECT_NEAR(solution.x(0), 1.0, 1e-9);
  EXPECT_NEAR(solution.x(1), 1.0, 1e-9);
  EXPECT_NEAR(solution.levels[1].violation(0), -1.0, 1e-9);
  EXPECT_EQ(solution.message, "");
}

// The reference of a damped level is the minimum-norm solution of the
// higher levels in both solvers; the damped optimum is unique, so x agrees.
TEST(Hcod, RandomDampedHierarchiesAgreeWithTheCascade) {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (const int max_variables : {30, 80}) {
    std::mt19937 rng(5 + max_variables);
    test::RandomHierarchyOptions options;
    options.max_variables = max_variables;
    int damped_levels = 0;
    for (int trial = 0; trial < 300; ++trial) {
      HqpProblem problem = test::random_hierarchy(rng, options);
      for (HqpLevel& level : problem.levels) {
        if (uniform(rng) < 0.4) {
          level.damping = std::pow(10.0, -2.0 + 3.0 * uniform(rng));
          ++damped_levels;
        }
      }
      CascadeHqpSolver cascade;
      HcodSolver hcod;
      HqpSolution reference, solution;
      cascade.solve(problem, reference);
      hcod.solve(problem, solution);
      ASSERT_EQ(reference.status, HqpStatus::optimal) << "trial " << trial;
      ASSERT_EQ(solution.status, HqpStatus::optimal)
          << "trial " << trial << ": " << solution.message;
      // Observed agreement ~1e-8 (the cascade's regularised QPs).
      EXPECT_LT((solution.x - reference.x).norm(),
                1e-7 * (1.0 + reference.x.norm()))
          << "n <= " << max_variables << " trial " << trial;
      EXPECT_EQ(compare_levels(solution, reference, 1e-7), "")
          << "n <= " << max_variables << " trial " << trial;
    }
    EXPECT_GT(damped_levels, 300);
  }
}

TEST(Hcod, InvalidInputNamesLevelAndRow) {
  HqpProblem problem;
  problem.num_variables = 2;
  problem.levels.push_back(
      make_level(Eigen::RowVector2d{1, 1}, values({1}), values({1}), "top"));
  Eigen::Matrix<double, 2, 2> A{{1, 0}, {0, 1}};
  A(1, 0) = std::numeric_limits<double>::quiet_NaN();
  problem.levels.push_back(
      make_level(A, values({0, 0}), values({1, 1}), "bad"));
  HcodSolver solver;
  HqpSolution solution;
  solver.solve(problem, solution);
  EXPECT_EQ(solution.status, HqpStatus::invalid_input);
  EXPECT_NE(solution.message.find("level 1 ('bad')"), std::string::npos)
      << solution.message;
  EXPECT_NE(solution.message.find("row 1"), std::string::npos)
      << solution.message;
  problem.levels[1].A(1, 0) = 0.0;
  problem.levels[1].lower(0) = 2.0;  // lower > upper
  solver.solve(problem, solution);
  EXPECT_EQ(solution.status, HqpStatus::invalid_input);
  EXPECT_NE(solution.message.find("row 0"), std::string::npos)
      << solution.message;
  problem.levels[1].lower(0) = 0.0;
  solver.solve(problem, solution);
  EXPECT_EQ(solution.status, HqpStatus::optimal) << solution.message;
}

TEST(Hcod, IterationLimitIsReported) {
  HqpProblem problem;
  problem.num_variables = 20;
  std::srand(4);
  Eigen::MatrixXd A = Eigen::MatrixXd::Random(30, 20);
  problem.levels.push_back(make_level(A, Eigen::VectorXd::Constant(30, 1.0),
                                      Eigen::VectorXd::Constant(30, 2.0),
                                      "box"));
  HcodSolver solver;
  solver.settings().auto_warm_start = false;
  HqpSolution solution;
  solver.solve(problem, solution);
  ASSERT_EQ(solution.status, HqpStatus::optimal);
  ASSERT_GT(solution.iterations, 2);
  solver.settings().max_iterations = 1;
  solver.solve(problem, solution);
  EXPECT_EQ(solution.status, HqpStatus::iteration_limit);
  EXPECT_EQ(solution.iterations, 1);
  EXPECT_NE(solution.message.find("level 0 ('box')"), std::string::npos)
      << solution.message;
}

struct Agreement {
  int trials = 0, infeasible_levels = 0, levels = 0;
  int cascade_less_accurate = 0, iterations = 0;
  // Count (instead of fail on) disagreements, printing them.
  bool count_disagreements = false;
  int disagreements = 0;
};

void run_agreement(std::uint32_t seed, const test::RandomHierarchyOptions& o,
                   int trials, Agreement& stats, double slack = 1e-6,
                   double tolerance = 1e-8) {
  std::mt19937 rng(seed);
  CascadeHqpSolver cascade;
  HcodSolver hcod;
  HqpSolution reference, solution;
  for (int trial = 0; trial < trials; ++trial) {
    const HqpProblem problem = test::random_hierarchy(rng, o);
    cascade.reset();
    hcod.reset();
    cascade.solve(problem, reference);
    ASSERT_EQ(reference.status, HqpStatus::optimal) << "trial " << trial;
    hcod.solve(problem, solution);
    ASSERT_EQ(solution.status, HqpStatus::optimal)
        << "seed " << seed << " trial " << trial << ": " << solution.message;
    const std::string comparison = compare_levels(
        solution, reference, tolerance, slack, &stats.cascade_less_accurate, &problem);
    if (stats.count_disagreements && !comparison.empty()) {
      ++stats.disagreements;
      std::printf("seed %u trial %d: %s\n", seed, trial, comparison.c_str());
    } else {
      ASSERT_EQ(comparison, "") << "seed " << seed << " trial " << trial
        << " (n = " << problem.num_variables
        << ", levels = " << problem.levels.size() << ")";
    }
    ASSERT_EQ(test::check_lexicographic(problem, solution, 1e-6), "")
        << "seed " << seed << " trial " << trial;
    ++stats.trials;
    stats.iterations += solution.iterations;
    for (const auto& level : solution.levels) {
      ++stats.levels;
      if (level.violation_norm > 1e-6) ++stats.infeasible_levels;
    }
  }
}

TEST(Hcod, RandomHierarchiesAgreeWithTheCascade) {
  Agreement stats;
  run_agreement(2024, test::RandomHierarchyOptions{}, 1000, stats);
  EXPECT_EQ(stats.trials, 1000);
  // At most a few percent of the problems hit the cascade's accuracy limit.
  EXPECT_LT(stats.cascade_less_accurate, stats.trials / 20);
  std::printf("%d trials, %d levels (%d infeasible), %d where the cascade is "
              "less accurate than 1e-8, %d HCOD iterations\n",
              stats.trials, stats.levels, stats.infeasible_levels,
              stats.cascade_less_accurate, stats.iterations);
  EXPECT_GT(stats.infeasible_levels, 500);
}

TEST(Hcod, RandomOverdeterminedHierarchiesAgreeWithTheCascade) {
  test::RandomHierarchyOptions options;
  options.max_variables = 6;
  Agreement stats;
  run_agreement(31, options, 1000, stats);
  EXPECT_EQ(stats.trials, 1000);
  // At most a few percent of the problems hit the cascade's accuracy limit.
  EXPECT_LT(stats.cascade_less_accurate, stats.trials / 20);
  std::printf("%d trials, %d levels (%d infeasible), %d where the cascade is "
              "less accurate than 1e-8, %d HCOD iterations\n",
              stats.trials, stats.levels, stats.infeasible_levels,
              stats.cascade_less_accurate, stats.iterations);
}

TEST(Hcod, RandomBadlyScaledHierarchiesAgreeWithTheCascade) {
  test::RandomHierarchyOptions options;
  options.row_scale_decades = 2.0;
  Agreement stats;
  stats.count_disagreements = true;
  // Rows scaled by up to 100 (violations up to 1e4 times larger): the
  // cascade's regularisation bias grows accordingly (errors up to ~1e-5 in
  // a level, and ~1e-9 in a higher level shifting the lower ones by ~1e-7
  // seen), so agreement is only required to 1e-6 relative here, with the
  // one-sided exception (HCOD better) up to 1e-4.
  run_agreement(47, options, 500, stats, 1e-4, 1e-6);
  EXPECT_EQ(stats.trials, 500);
  // At most a few percent of the problems hit the cascade's accuracy limit.
  EXPECT_LE(stats.disagreements, stats.trials / 50);
  std::printf("badly scaled: %d disagreements beyond 1e-6\n",
              stats.disagreements);
  std::printf("%d trials, %d levels (%d infeasible), %d where the cascade is "
              "less accurate than 1e-8, %d HCOD iterations\n",
              stats.trials, stats.levels, stats.infeasible_levels,
              stats.cascade_less_accurate, stats.iterations);
}

// The problems of a stress run (rows scaled by 10^+-2 and 10^+-1, random_hierarchy seeds
// 1000-1019, 1000 trials each) on which the search once failed: it went round until the
// iteration limit (own rows of an infeasible level flipping between their bounds through a
// removal and a re-entry), or stopped with a row held inside its bounds (a row of small
// norm, its residual compared in gradient units) or with a wrong-signed multiplier (a row
// held beyond its bound by less than the tolerance, released for a lower level and pulled
// back at once). Every one must now be optimal and pass the checker.
TEST(Hcod, BadlyScaledProblemsThatOnceCycledOrStoppedWrongAreSolved) {
  struct Case {
    std::uint32_t seed;
    int trial;
    double decades;
  };
  const Case cases[] = {{1000, 471, 2.0}, {1000, 900, 2.0}, {1005, 482, 2.0}, {1005, 544, 2.0},
                        {1007, 222, 2.0}, {1007, 603, 2.0}, {1008, 669, 2.0}, {1016, 408, 2.0},
                        {1004, 973, 1.0}, {1005, 544, 1.0}, {1008, 669, 1.0}, {1010, 364, 1.0}};
  for (const Case& c : cases) {
    std::mt19937 rng(c.seed);
    test::RandomHierarchyOptions options;
    options.row_scale_decades = c.decades;
    HqpProblem problem;
    for (int trial = 0; trial <= c.trial; ++trial) problem = test::random_hierarchy(rng, options);
    HcodSolver hcod;
    HqpSolution solution;
    hcod.solve(problem, solution);
    const std::string label = "seed " + std::to_string(c.seed) + " trial " +
                              std::to_string(c.trial) + " (10^+-" +
                              std::to_string(static_cast<int>(c.decades)) + ")";
    EXPECT_EQ(solution.status, HqpStatus::optimal) << label << ": " << solution.message;
    if (solution.status == HqpStatus::optimal) {
      EXPECT_EQ(test::check_lexicographic(problem, solution, 1e-6), "") << label;
    }
  }
}

// Cold solves by both solvers: the same levels (to `tolerance`), the same x (unique with the
// final minimum-norm level) and the cascade's solution certified lexicographic.
void expect_same_unique_optimum(const HqpProblem& problem, double tolerance) {
  CascadeHqpSolver cascade;
  HcodSolver hcod;
  HqpSolution reference, solution;
  cascade.solve(problem, reference);
  ASSERT_EQ(reference.status, HqpStatus::optimal);
  hcod.solve(problem, solution);
  ASSERT_EQ(solution.status, HqpStatus::optimal);
  EXPECT_EQ(compare_levels(solution, reference, tolerance), "");
  EXPECT_LE((solution.x - reference.x).norm(), 1e-6 * (1.0 + solution.x.norm()));
  EXPECT_EQ(test::check_lexicographic(problem, reference, 1e-6), "");
}

// A posture-like last level, rows with one nonzero entry each (the cascade projects them by
// gathering rows of its null-space basis): half of the trials select every variable once,
// so that the level pins x down (where the levels above took freedom, the cascade's rank
// certificate lets it skip its rank-revealing QR); the other
// half select a random subset with repetitions and a zero row, so that the level may leave
// freedom to the final minimum-norm level. Both solvers must agree and pass the checker.
TEST(Hcod, HierarchiesEndingInASelectionLevelAgreeWithTheCascade) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> scale(0.5, 2.0);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 300; ++trial) {
    test::RandomHierarchyOptions options;
    options.max_variables = 30;
    options.max_levels = 4;
    HqpProblem problem = test::random_hierarchy(rng, options);
    const int n = problem.num_variables;
    const bool selects_all = trial % 2 == 0;
    const int rows = selects_all ? n : 1 + static_cast<int>(rng() % n);
    std::vector<int> permutation(n);
    for (int j = 0; j < n; ++j) permutation[j] = j;
    std::shuffle(permutation.begin(), permutation.end(), rng);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows, n);
    for (int i = 0; i < rows; ++i) {
      const int column = selects_all ? permutation[i] : static_cast<int>(rng() % n);
      if (selects_all || i + 1 < rows) A(i, column) = scale(rng);
    }
    Eigen::VectorXd target(rows);
    for (int i = 0; i < rows; ++i) target(i) = normal(rng);
    problem.levels.push_back(test::make_level(A, target, target, "posture"));
    SCOPED_TRACE("trial " + std::to_string(trial));
    expect_same_unique_optimum(problem, 1e-8);
  }
}

// Contact-like hierarchies, the walking stack's structure: dynamics equalities on u and the
// point forces, then per point a normal force in [0, cap] and the four faces of its friction
// pyramid (5 rows on 3 variables: at the apex, f = 0, two of them are dependent), then
// tasks and a posture on u. Points that carry no force sit at that degenerate vertex, so
// the contact level's factors have dependent rows while rows come and go (the updates with
// a W factor: a row that raises the rank, a removal that lowers it). Cold, then warm on
// the problem drifted as from one tick to the next, HCOD must agree with the cascade and
// pass the checker.
TEST(Hcod, ContactPyramidsAtTheirApexAgreeWithTheCascade) {
  std::mt19937 rng(79);
  std::normal_distribution<double> normal;
  auto gaussian = [&](int rows, int cols) { return test::gaussian(rng, normal, rows, cols); };
  HcodSolver hcod;  // one solver: each trial's second solve is warm
  for (int trial = 0; trial < 200; ++trial) {
    const int nu = 8 + static_cast<int>(rng() % 8), points = 2 + static_cast<int>(rng() % 5);
    const int n = nu + 3 * points;
    const double mu = 0.6, cap = trial % 3 == 0 ? 0.5 : kInfinity;
    const Eigen::MatrixXd D = gaussian(6, n), task = gaussian(4, nu);
    const Eigen::VectorXd d = 3.0 * gaussian(6, 1), target = gaussian(4, 1),
                          posture = gaussian(nu, 1);
    for (int tick = 0; tick < 2; ++tick) {
      const double drift = tick == 0 ? 0.0 : 1e-3;
      HqpProblem problem;
      problem.num_variables = n;
      const Eigen::MatrixXd Dt = D + drift * gaussian(6, n);
      problem.levels.push_back(make_level(Dt, d, d, "dynamics"));
      Eigen::MatrixXd C = Eigen::MatrixXd::Zero(5 * points, n);
      Eigen::VectorXd lower(5 * points), upper(5 * points);
      for (int k = 0; k < points; ++k) {
        const int f = nu + 3 * k, r = 5 * k;
        C(r, f + 2) = 1.0;  // normal force
        lower(r) = 0.0;
        upper(r) = cap;
        for (int face = 0; face < 4; ++face) {  // +-f_t - mu f_n <= 0
          C(r + 1 + face, f + face / 2) = face % 2 == 0 ? 1.0 : -1.0;
          C(r + 1 + face, f + 2) = -mu;
          lower(r + 1 + face) = -kInfinity;
          upper(r + 1 + face) = 0.0;
        }
      }
      problem.levels.push_back(make_level(C, lower, upper, "contacts"));
      Eigen::MatrixXd T = Eigen::MatrixXd::Zero(4, n);
      T.leftCols(nu) = task + drift * gaussian(4, nu);
      problem.levels.push_back(make_level(T, target, target, "tasks"));
      Eigen::MatrixXd P = Eigen::MatrixXd::Zero(nu, n);
      P.leftCols(nu).setIdentity();
      problem.levels.push_back(make_level(P, posture, posture, "posture"));
      SCOPED_TRACE("trial " + std::to_string(trial) + " tick " + std::to_string(tick));
      CascadeHqpSolver cascade;
      HqpSolution reference, solution;
      cascade.solve(problem, reference);
      ASSERT_EQ(reference.status, HqpStatus::optimal);
      hcod.solve(problem, solution);
      ASSERT_EQ(solution.status, HqpStatus::optimal) << solution.message;
      EXPECT_EQ(compare_levels(solution, reference, 1e-8), "");
      EXPECT_EQ(test::check_lexicographic(problem, solution, 1e-6), "");
    }
  }
}

// A last level with more rows than the freedom left but rank one short of it on that freedom
// (rows = combinations of the higher level's rows and of r - 1 directions of its null space,
// scaled by up to 10): the cascade must not take it for a level that pins x down (its rank
// certificate would then leave the final minimum-norm level nothing to move). With the
// certificate reduced to "the Cholesky factor exists", 84 of these checks fail. (Rows
// nearly dependent at round-off level, where the certificate's trace test matters, are
// not produced here.)
TEST(Hcod, ALevelOneRankShortOfTheFreedomLeftIsNotTakenForFullRank) {
  std::mt19937 rng(78);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> decades(-1.0, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 6 + static_cast<int>(rng() % 10);
    const int fixed = 1 + static_cast<int>(rng() % (n - 3));
    const int freedom = n - fixed;
    auto gaussian = [&](int rows, int cols) { return test::gaussian(rng, normal, rows, cols); };
    const Eigen::MatrixXd A0 = gaussian(fixed, n);
    // r - 1 directions of the null space of A0.
    const Eigen::MatrixXd null_space =
        Eigen::FullPivLU<Eigen::MatrixXd>(A0).kernel().leftCols(freedom - 1);
    const int rows = freedom + 1 + static_cast<int>(rng() % 4);
    Eigen::MatrixXd A1 = gaussian(rows, freedom - 1) * null_space.transpose() +
                         gaussian(rows, fixed) * A0;
    for (int i = 0; i < rows; ++i) A1.row(i) *= std::pow(10.0, decades(rng));
    const Eigen::VectorXd b0 = gaussian(fixed, 1), b1 = gaussian(rows, 1);
    HqpProblem problem;
    problem.num_variables = n;
    problem.levels.push_back(test::make_level(A0, b0, b0, "fixed"));
    problem.levels.push_back(test::make_level(A1, b1, b1, "one rank short"));
    // One direction is left to the minimum-norm level: the same x means it was used.
    SCOPED_TRACE("trial " + std::to_string(trial));
    expect_same_unique_optimum(problem, 1e-6);
  }
}

// The crash start only changes the path: with it (the default) and without it (rows enter one
// per iteration), cold searches reach the same optimal violations.
TEST(Hcod, CrashStartReachesTheSameOptimumAsOneRowAtATime) {
  std::mt19937 rng(2025);
  HcodSolver crash, one_at_a_time;
  crash.settings().auto_warm_start = false;
  one_at_a_time.settings().auto_warm_start = false;
  one_at_a_time.settings().crash_start = false;
  ASSERT_TRUE(crash.settings().crash_start);
  HqpSolution a, b;
  int differing_paths = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const HqpProblem problem = test::random_hierarchy(rng, test::RandomHierarchyOptions{});
    crash.solve(problem, a);
    one_at_a_time.solve(problem, b);
    ASSERT_EQ(a.status, HqpStatus::optimal) << "trial " << trial << ": " << a.message;
    ASSERT_EQ(b.status, HqpStatus::optimal) << "trial " << trial << ": " << b.message;
    ASSERT_EQ(compare_levels(a, b, 1e-8), "") << "trial " << trial;
    ASSERT_EQ(test::check_lexicographic(problem, a, 1e-6), "") << "trial " << trial;
    ASSERT_EQ(test::check_lexicographic(problem, b, 1e-6), "") << "trial " << trial;
    if (a.iterations != b.iterations) ++differing_paths;
  }
  EXPECT_GT(differing_paths, 100);  // the crash start did change the searches
}

// A feasible QP level like TSID's: equalities and two-sided inequalities around a feasible
// point x0, some of them redundant (repeated equalities, inequalities through x0's vertex),
// with a second, least-squares level in half of the trials.
HqpProblem random_feasible_qp(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  const int n = 10 + static_cast<int>(rng() % 71);
  const int equalities = static_cast<int>(rng() % (n / 2 + 1));
  const int inequalities = 5 + static_cast<int>(rng() % 40);
  auto gaussian = [&](int rows, int cols) { return test::gaussian(rng, normal, rows, cols); };
  const Eigen::VectorXd x0 = 3.0 * gaussian(n, 1);
  Eigen::MatrixXd A(equalities + inequalities, n);
  A = gaussian(equalities + inequalities, n);
  if (equalities >= 2) A.row(equalities - 1) = A.row(0) - 2.0 * A.row(1);  // dependent
  Eigen::VectorXd lower = A * x0, upper = A * x0;
  for (int i = equalities; i < equalities + inequalities; ++i) {
    // A quarter touch x0 (a degenerate vertex where several meet), a third are one-sided.
    if (rng() % 4 != 0) lower(i) -= 0.2 + std::abs(normal(rng));
    upper(i) += rng() % 3 == 0 ? std::numeric_limits<double>::infinity()
                               : 0.2 + std::abs(normal(rng));
  }
  HqpProblem problem;
  problem.num_variables = n;
  problem.levels.push_back(test::make_level(A, lower, upper, "qp"));
  if (rng() % 2 == 0) {
    const int rows = 1 + static_cast<int>(rng() % n);
    const Eigen::VectorXd target = gaussian(rows, 1);
    problem.levels.push_back(test::make_level(gaussian(rows, n), target, target, "cost"));
  }
  return problem;
}

// The dual start only changes the path: with it (the default) and without it, cold searches
// reach the same optimum, on random hierarchies and on feasible QP levels, where it takes
// fewer iterations (its purpose).
TEST(Hcod, DualStartReachesTheSameOptimumAsThePrimalSearch) {
  std::mt19937 rng(2026);
  HcodSolver dual, primal;
  dual.settings().auto_warm_start = false;
  primal.settings().auto_warm_start = false;
  primal.settings().dual_start = false;
  ASSERT_TRUE(dual.settings().dual_start);
  HqpSolution a, b;
  int differing_paths = 0;
  long qp_iterations_dual = 0, qp_iterations_primal = 0;
  int single_levels = 0, primal_after_dual = 0, dual_in_hierarchies = 0;
  for (int trial = 0; trial < 800; ++trial) {
    const bool qp = trial % 2 == 1;
    const HqpProblem problem =
        qp ? random_feasible_qp(rng) : test::random_hierarchy(rng, test::RandomHierarchyOptions{});
    dual.solve(problem, a);
    primal.solve(problem, b);
    ASSERT_EQ(a.status, HqpStatus::optimal) << "trial " << trial << ": " << a.message;
    ASSERT_EQ(b.status, HqpStatus::optimal) << "trial " << trial << ": " << b.message;
    ASSERT_EQ(compare_levels(a, b, 1e-8), "") << "trial " << trial;
    ASSERT_LE((a.x - b.x).norm(), 1e-7 * std::max(1.0, b.x.norm())) << "trial " << trial;
    ASSERT_EQ(test::check_lexicographic(problem, a, 1e-6), "") << "trial " << trial;
    if (!qp && dual.dual_start_iterations() > 0) ++dual_in_hierarchies;
    if (a.iterations != b.iterations) ++differing_paths;
    if (qp) {
      qp_iterations_dual += a.iterations;
      qp_iterations_primal += b.iterations;
    }
    // A single feasible level is the dual start's whole problem: it ends at the optimum, and
    // the primal search has nothing to change.
    if (qp && problem.levels.size() == 1) {
      ++single_levels;
      if (a.iterations != dual.dual_start_iterations()) ++primal_after_dual;
    }
  }
  EXPECT_GT(single_levels, 150);
  EXPECT_LE(primal_after_dual, single_levels / 100) << single_levels << " single levels";
  EXPECT_GT(differing_paths, 300);  // the dual start did change the searches
  // ... of the random hierarchies too (levels entered in turn, rows of higher levels).
  EXPECT_GT(dual_in_hierarchies, 100);
  EXPECT_LT(qp_iterations_dual, qp_iterations_primal);
  std::printf("feasible QP levels: %ld iterations with the dual start, %ld without; %d of %d"
              " single levels needed primal iterations after it; the dual start ran in %d of"
              " 400 random hierarchies\n",
              qp_iterations_dual, qp_iterations_primal, primal_after_dual, single_levels,
              dual_in_hierarchies);
}

// The dual start also runs without the final min-norm level (its own objective stays
// min ||x||^2, only a guess then) and in the reference search before a damped level: the
// optimal violations stay those of the primal search alone.
TEST(Hcod, DualStartKeepsTheOptimumWithoutTheMinNormLevelAndWithDamping) {
  std::mt19937 rng(2027);
  int ran = 0;
  for (int trial = 0; trial < 300; ++trial) {
    HqpProblem problem = trial % 2 == 0 ? random_feasible_qp(rng)
                                        : test::random_hierarchy(rng, test::RandomHierarchyOptions{});
    const bool damped = trial % 3 == 0 && problem.levels.size() > 1;
    if (damped) problem.levels.back().damping = 0.1;
    HcodSolver dual, primal;
    for (HcodSolver* solver : {&dual, &primal}) {
      solver->settings().auto_warm_start = false;
      solver->settings().final_min_norm = damped;  // damped trials keep it (x unique)
    }
    primal.settings().dual_start = false;
    HqpSolution a, b;
    dual.solve(problem, a);
    primal.solve(problem, b);
    ASSERT_EQ(a.status, HqpStatus::optimal) << "trial " << trial << ": " << a.message;
    ASSERT_EQ(b.status, HqpStatus::optimal) << "trial " << trial << ": " << b.message;
    ASSERT_EQ(compare_levels(a, b, 1e-8), "") << "trial " << trial;
    if (!damped) {  // the checker covers undamped levels only
      ASSERT_EQ(test::check_lexicographic(problem, a, 1e-6), "") << "trial " << trial;
    }
    if (dual.dual_start_iterations() > 0) ++ran;
  }
  EXPECT_GT(ran, 100);
}

// An empty last level: the minimum-norm step goes through it (no rows, no reflectors).
TEST(Hcod, AnEmptyLastLevelLeavesTheMinimumNormSolution) {
  HqpProblem problem;
  problem.num_variables = 3;
  problem.levels.push_back(make_level(Eigen::RowVector3d{1, 1, 0}, values({2}), values({2}), "sum"));
  problem.levels.push_back(
      make_level(Eigen::MatrixXd(0, 3), Eigen::VectorXd(0), Eigen::VectorXd(0), "empty"));
  HcodSolver solver;
  HqpSolution solution;
  solver.solve(problem, solution);
  ASSERT_EQ(solution.status, HqpStatus::optimal) << solution.message;
  EXPECT_NEAR(solution.x(0), 1.0, 1e-12);
  EXPECT_NEAR(solution.x(1), 1.0, 1e-12);
  EXPECT_NEAR(solution.x(2), 0.0, 1e-12);
}

// A search stopped by the iteration cap, also inside the crash start and the damped levels'
// extra searches, still reports from factors of its active set (in a Debug build Eigen's size
// checks catch stale ones): finite x, multipliers finite or NaN (eliminated rows), never Inf.
TEST(Hcod, IterationCapAnywhereLeavesAConsistentReport) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  test::RandomHierarchyOptions options;
  options.max_variables = 30;
  int limited = 0;
  for (int trial = 0; trial < 150; ++trial) {
    HqpProblem problem = test::random_hierarchy(rng, options);
    for (HqpLevel& level : problem.levels) {
      if (uniform(rng) < 0.3) level.damping = 0.1;
    }
    for (const int cap : {1, 2, 3, 5, 8}) {
      HcodSolver solver;
      solver.settings().auto_warm_start = false;
      solver.settings().max_iterations = cap;
      HqpSolution solution;
      solver.solve(problem, solution);
      ASSERT_TRUE(solution.status == HqpStatus::optimal ||
                  solution.status == HqpStatus::iteration_limit)
          << "trial " << trial << " cap " << cap << ": " << solution.message;
      ASSERT_TRUE(solution.x.allFinite()) << "trial " << trial << " cap " << cap;
      for (const auto& level : solution.levels) {
        ASSERT_FALSE(level.multipliers.array().isInf().any())
            << "trial " << trial << " cap " << cap;
      }
      if (solution.status == HqpStatus::iteration_limit) {
        ++limited;
        EXPECT_LE(solution.iterations, cap) << "trial " << trial;
      }
    }
  }
  EXPECT_GT(limited, 300);
}

// The multipliers of two solves that end on the same active set: the same rows fixed (NaN)
// and the same values. A warm solve of an unchanged problem computes them through the
// reflectors and coupling blocks of its lazy factorisation, the cold one through formed Y's,
// so this checks the lazy products (the lexicographic checker accepts any valid multipliers).
std::string compare_multipliers(const HqpSolution& a, const HqpSolution& b) {
  for (std::size_t k = 0; k < a.levels.size(); ++k) {
    const Eigen::VectorXd& x = a.levels[k].multipliers;
    const Eigen::VectorXd& y = b.levels[k].multipliers;
    const double scale = 1.0 + y.unaryExpr([](double v) { return std::isnan(v) ? 0.0 : v; })
                                   .lpNorm<Eigen::Infinity>();
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      if (std::isnan(x(i)) != std::isnan(y(i)) ||
          (!std::isnan(y(i)) && std::abs(x(i) - y(i)) > 1e-7 * scale)) {
        std::ostringstream out;
        out << "level " << k << " row " << i << ": " << x(i) << " vs " << y(i);
        return out.str();
      }
    }
  }
  return "";
}

TEST(Hcod, WarmStartGivesSameAnswerInNoMoreIterations) {
  std::mt19937 rng(99);
  test::RandomHierarchyOptions options;
  options.max_variables = 40;
  int multipliers_compared = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const HqpProblem problem = test::random_hierarchy(rng, options);
    HcodSolver solver;
    HqpSolution cold, warm, seeded;
    solver.solve(problem, cold);
    ASSERT_EQ(cold.status, HqpStatus::optimal);
    solver.solve(problem, warm);  // reuses the kept active set
    ASSERT_EQ(warm.status, HqpStatus::optimal);
    const double scale = 1.0 + cold.x.norm();
    EXPECT_LT((warm.x - cold.x).norm(), 1e-7 * scale) << "trial " << trial;
    EXPECT_LE(warm.iterations, cold.iterations) << "trial " << trial;
    if (warm.iterations == 0) {  // the same active set
      EXPECT_EQ(compare_multipliers(warm, cold), "") << "trial " << trial;
      ++multipliers_compared;
    }
    HcodSolver fresh;
    fresh.set_warm_start(cold);  // seeded from a solution's active sets
    fresh.solve(problem, seeded);
    ASSERT_EQ(seeded.status, HqpStatus::optimal);
    EXPECT_LT((seeded.x - cold.x).norm(), 1e-7 * scale) << "trial " << trial;
    EXPECT_LE(seeded.iterations, cold.iterations) << "trial " << trial;
    EXPECT_EQ(compare_levels(seeded, cold, 1e-8), "") << "trial " << trial;
    EXPECT_EQ(test::check_lexicographic(problem, seeded, 1e-6), "");
  }
  EXPECT_GT(multipliers_compared, 150);
}

TEST(Hcod, StaleWarmStartOnDriftingProblemsStaysOptimal) {
  std::mt19937 rng(123);
  std::normal_distribution<double> normal;
  test::RandomHierarchyOptions options;
  options.max_variables = 40;
  for (int trial = 0; trial < 60; ++trial) {
    HqpProblem problem = test::random_hierarchy(rng, options);
    HcodSolver solver;
    CascadeHqpSolver cascade;
    HqpSolution solution, reference;
    for (int tick = 0; tick < 10; ++tick) {
      for (auto& level : problem.levels) {
        for (int i = 0; i < level.num_rows(); ++i) {
          const double shift = 0.05 * normal(rng);
          level.lower(i) += shift;
          level.upper(i) += shift;
          level.A.row(i) *= 1.0 + 0.01 * normal(rng);
        }
      }
      solver.solve(problem, solution);
      cascade.solve(problem, reference);
      ASSERT_EQ(solution.status, HqpStatus::optimal);
      ASSERT_EQ(compare_levels(solution, reference, 1e-8, 1e-6), "")
          << "trial " << trial << " tick " << tick;
      ASSERT_EQ(test::check_lexicographic(problem, solution, 1e-6), "")
          << "trial " << trial << " tick " << tick;
    }
  }
}

}  // namespace
}  // namespace foothold::hqp
