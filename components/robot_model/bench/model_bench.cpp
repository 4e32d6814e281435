// Per-tick cost of the model algorithms (Release, one core). Run:
//   foothold_robot_model_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>

#include "foothold/model/robot_model.hpp"
#ifdef FOOTHOLD_HAVE_SIMBODY
#include "foothold/model/simbody_model.hpp"
#endif

namespace fm = foothold::model;

namespace {

std::string jvrc1Path() {
  const char* env = std::getenv("FOOTHOLD_SHARED_DIR");
  const std::string shared = env != nullptr && *env != '\0' ? std::string(env) : std::string(FOOTHOLD_SOURCE_DIR) + "/../shared";
  const std::string path = shared + "/robots/jvrc1/jvrc1.urdf";
  return std::ifstream(path).good() ? path : std::string();
}

/// foothold's HRP-2-class humanoid (30 joints, nv = 36), shipped in sim/robots/hrp2.
std::string hrp2Path() { return std::string(FOOTHOLD_SOURCE_DIR) + "/sim/robots/hrp2/hrp2.urdf"; }

struct Fixture {
  std::unique_ptr<fm::RobotModel> model;
  fm::RobotData data;
  Eigen::VectorXd q, v;
  std::vector<fm::FrameIndex> contact_frames;
  Eigen::MatrixXd J;
};

Fixture& fixture(bool jvrc1) {
  static std::unique_ptr<Fixture> fixtures[2];
  std::unique_ptr<Fixture>& f = fixtures[jvrc1 ? 1 : 0];
  if (!f) {
    f = std::make_unique<Fixture>();
    if (jvrc1) {
      f->model = std::make_unique<fm::RobotModel>(fm::RobotModel::from_urdf_file(jvrc1Path()));
      for (const char* name : {"R_ANKLE_P_S", "L_ANKLE_P_S", "R_WRIST_Y_S", "L_WRIST_Y_S"}) {
        f->contact_frames.push_back(f->model->frame_index(name));
      }
    } else {
      f->model = std::make_unique<fm::RobotModel>(fm::RobotModel::from_urdf_file(hrp2Path()));
      for (const char* name : {"RLEG_LINK5", "LLEG_LINK5", "RARM_LINK6", "LARM_LINK6"})
        f->contact_frames.push_back(f->model->frame_index(name));
    }
    f->data = fm::make_data(*f->model);
    std::mt19937_64 rng(5);
    f->q = fm::random_configuration(*f->model, rng);
    f->v = fm::random_velocity(*f->model, rng);
    f->J.resize(6, f->model->nv());
  }
  return *f;
}

bool skipIfMissing(benchmark::State& state, bool jvrc1) {
  if (jvrc1 && jvrc1Path().empty()) {
    state.SkipWithError("jvrc1.urdf not found (set FOOTHOLD_SHARED_DIR)");
    return true;
  }
  return false;
}

void BM_PerTickSet(benchmark::State& state) {
  const bool jvrc1 = state.range(0) != 0;
  if (skipIfMissing(state, jvrc1)) return;
  Fixture& f = fixture(jvrc1);
  const fm::RobotModel& model = *f.model;
  for (auto _ : state) {
    fm::forward_kinematics(model, f.data, f.q, f.v);
    fm::crba(model, f.data, f.q);
    fm::nonlinear_effects(model, f.data, f.q, f.v);
    for (fm::FrameIndex frame : f.contact_frames) {
      fm::frame_jacobian(model, f.data, frame, fm::ReferenceFrame::LocalWorldAligned, f.J);
      benchmark::DoNotOptimize(fm::frame_drift(model, f.data, frame, fm::ReferenceFrame::LocalWorldAligned));
      benchmark::ClobberMemory();
    }
    fm::com_jacobian(model, f.data);
    fm::com_drift(model, f.data);
    benchmark::DoNotOptimize(f.data.A.data());
    benchmark::DoNotOptimize(f.data.b.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(std::string(jvrc1 ? "jvrc1" : "hrp2") + " nv=" + std::to_string(model.nv()));
}

void BM_Crba(benchmark::State& state) {
  const bool jvrc1 = state.range(0) != 0;
  if (skipIfMissing(state, jvrc1)) return;
  Fixture& f = fixture(jvrc1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(fm::crba(*f.model, f.data, f.q).data());
    benchmark::ClobberMemory();
  }
}

void BM_Rnea(benchmark::State& state) {
  const bool jvrc1 = state.range(0) != 0;
  if (skipIfMissing(state, jvrc1)) return;
  Fixture& f = fixture(jvrc1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(fm::nonlinear_effects(*f.model, f.data, f.q, f.v).data());
    benchmark::ClobberMemory();
  }
}

void BM_FrameJacobian(benchmark::State& state) {
  const bool jvrc1 = state.range(0) != 0;
  if (skipIfMissing(state, jvrc1)) return;
  Fixture& f = fixture(jvrc1);
  fm::forward_kinematics(*f.model, f.data, f.q, f.v);
  for (auto _ : state) {
    fm::frame_jacobian(*f.model, f.data, f.contact_frames[0], fm::ReferenceFrame::LocalWorldAligned, f.J);
    benchmark::DoNotOptimize(f.J.data());
    benchmark::ClobberMemory();
  }
}

void BM_ForwardKinematics(benchmark::State& state) {
  const bool jvrc1 = state.range(0) != 0;
  if (skipIfMissing(state, jvrc1)) return;
  Fixture& f = fixture(jvrc1);
  for (auto _ : state) {
    fm::forward_kinematics(*f.model, f.data, f.q, f.v);
    benchmark::ClobberMemory();
  }
}

void BM_ForwardDynamics(benchmark::State& state) {
  const bool jvrc1 = state.range(0) != 0;
  if (skipIfMissing(state, jvrc1)) return;
  Fixture& f = fixture(jvrc1);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(f.model->nv());
  for (auto _ : state) {
    benchmark::DoNotOptimize(fm::forward_dynamics(*f.model, f.data, f.q, f.v, tau).data());
    benchmark::ClobberMemory();
  }
}

#ifdef FOOTHOLD_HAVE_SIMBODY
void BM_SimbodyCalcM(benchmark::State& state) {
  const bool jvrc1 = state.range(0) != 0;
  if (skipIfMissing(state, jvrc1)) return;
  Fixture& f = fixture(jvrc1);
  fm::SimbodyRobot simbody(*f.model);
  simbody.set_state(f.q, f.v);
  SimTK::Matrix M;
  simbody.matter().calcM(simbody.state(), M);
  for (auto _ : state) {
    simbody.matter().calcM(simbody.state(), M);
    benchmark::DoNotOptimize(&M(0, 0));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_SimbodyCalcM)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
#endif

}  // namespace

// Arg 0: foothold's HRP-2-class humanoid (36 DoF), Arg 1: jvrc1 (50 DoF).
BENCHMARK(BM_PerTickSet)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Crba)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Rnea)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FrameJacobian)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ForwardKinematics)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ForwardDynamics)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
