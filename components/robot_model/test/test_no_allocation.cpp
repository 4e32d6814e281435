// The per-tick algorithms must not touch the heap once data is made. The whole malloc family
// (which also backs operator new and Eigen's allocator) is interposed to count calls.
#include <malloc.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "test_support.hpp"

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

namespace {
std::atomic<long> g_allocations{0};
}

extern "C" {
void* malloc(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t count, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, n);
}
void* realloc(void* p, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) { return memalign(alignment, n); }
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  *out = memalign(alignment, n);
  return *out != nullptr ? 0 : ENOMEM;
}
void free(void* p) { __libc_free(p); }
}

// operator new is counted explicitly too (in case libstdc++ does not route through malloc).
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  void* p = __libc_malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }

namespace foothold::model {
namespace {

class NoAllocation : public ::testing::TestWithParam<std::string> {};

TEST_P(NoAllocation, PerTickAlgorithms) {
  if (GetParam() == "jvrc1" && test::jvrc1Path().empty()) GTEST_SKIP() << "jvrc1.urdf not found";
  const RobotModel model = test::loadNamed(GetParam());
  RobotData data = make_data(model);
  std::mt19937_64 rng(99);
  const Eigen::VectorXd q = random_configuration(model, rng);
  const Eigen::VectorXd v = random_velocity(model, rng);
  const Eigen::VectorXd vdot = random_velocity(model, rng);
  const Eigen::VectorXd tau = random_velocity(model, rng);
  Eigen::VectorXd q_next(model.nq());
  Eigen::MatrixXd J(6, model.nv()), Jp(3, model.nv());
  const FrameIndex frame = model.nframes() - 1;
  const Eigen::Vector3d p_local(0.01, 0.02, 0.03);
  double sink = 0.0;

  const long before = g_allocations.load();
  forward_kinematics(model, data, q);
  forward_kinematics(model, data, q, v);
  for (ReferenceFrame rf : {ReferenceFrame::LocalWorldAligned, ReferenceFrame::Local}) {
    frame_jacobian(model, data, frame, rf, J);
    sink += frame_drift(model, data, frame, rf).sum();
    sink += frame_velocity(model, data, frame, rf).linear.sum();
  }
  point_jacobian(model, data, frame, p_local, Jp);
  sink += point_drift(model, data, frame, p_local).sum();
  sink += center_of_mass(model, data).sum();
  sink += com_jacobian(model, data).sum();
  sink += com_drift(model, data).sum();
  sink += crba(model, data, q)(0, 0);
  sink += nonlinear_effects(model, data, q, v).sum();
  sink += generalized_gravity(model, data, q).sum();
  sink += rnea(model, data, q, v, vdot).sum();
  sink += forward_dynamics(model, data, q, v, tau).sum();
  sink += kinetic_energy(model, data, q, v);
  integrate(model, q, v, 0.001, q_next);
  const long after = g_allocations.load();

  EXPECT_EQ(after - before, 0) << "heap allocations in the per-tick calls";
  EXPECT_TRUE(std::isfinite(sink));
  // Sanity: the counter does see allocations.
  const long probe = g_allocations.load();
  const Eigen::VectorXd allocated = Eigen::VectorXd::Zero(1000);
  EXPECT_GT(g_allocations.load(), probe);
  EXPECT_EQ(allocated.size(), 1000);
}

INSTANTIATE_TEST_SUITE_P(Models, NoAllocation, ::testing::Values("pendulum", "tree", "hrp2", "jvrc1"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace foothold::model
