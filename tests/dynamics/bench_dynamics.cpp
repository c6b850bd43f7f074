// Timings of each algorithm on the project's humanoid and on iCub (free flyer, nq 39,
// nv 38; tests/dynamics/models/icub.urdf). Each iteration uses the next of 256
// precomputed random states, as Pinocchio's timings do, so branch predictors and caches see
// varied inputs. Compare with the Pinocchio 3.7 figures of issue 4 (iCub, -O3
// -march=native): FK 1.46 us, RNEA 4.54, NLE 4.54, CRBA 2.75, all joint Jacobians 1.73,
// CoM 1.67, CoM + CoM Jacobian 3.76, ABA 8.96.
//
//   bench_dynamics --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "dynamics/math/aba.hpp"
#include "dynamics/math/center_of_mass.hpp"
#include "dynamics/math/centroidal.hpp"
#include "dynamics/math/cholesky.hpp"
#include "dynamics/math/configuration.hpp"
#include "dynamics/math/crba.hpp"
#include "dynamics/math/energy.hpp"
#include "dynamics/math/jacobian.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/rnea.hpp"
#include "dynamics/math/urdf.hpp"

using namespace sotvsa::dynamics;

namespace {

struct Setup {
  Model model;
  std::unique_ptr<Data> data;
  std::vector<Eigen::VectorXd> q, v, a;
  int frame = 0;  // a foot sole frame, for the per-frame benchmarks
};

constexpr int kStates = 256;

std::shared_ptr<Setup> make_setup(const std::string& path, const std::string& frame) {
  auto s = std::make_shared<Setup>();
  s->model = load_urdf(path);
  s->data = std::make_unique<Data>(s->model);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < kStates; ++i) {
    Eigen::VectorXd q(s->model.nq), v(s->model.nv), a(s->model.nv);
    random_configuration(s->model, rng, q);
    for (int k = 0; k < s->model.nv; ++k) {
      v[k] = u(rng);
      a[k] = u(rng);
    }
    s->q.push_back(q);
    s->v.push_back(v);
    s->a.push_back(a);
  }
  s->frame = s->model.frame_id(frame);
  return s;
}

using Algorithm = std::function<void(Setup&, int)>;

void add(const std::string& robot, const std::shared_ptr<Setup>& s, const std::string& name,
         Algorithm f) {
  benchmark::RegisterBenchmark((robot + "/" + name).c_str(), [s, f](benchmark::State& st) {
    int i = 0;
    for (auto _ : st) {
      f(*s, i);
      benchmark::ClobberMemory();
      i = (i + 1) % kStates;
    }
  })->Unit(benchmark::kMicrosecond);
}

void register_robot(const std::string& robot, const std::string& path, const std::string& frame) {
  if (!std::filesystem::exists(path)) {
    std::fprintf(stderr, "bench_dynamics: %s not found, %s benchmarks skipped\n", path.c_str(),
                 robot.c_str());
    return;
  }
  const auto s = make_setup(path, frame);
  add(robot, s, "forward_kinematics", [](Setup& x, int i) {
    forward_kinematics(x.model, *x.data, x.q[i]);
  });
  add(robot, s, "forward_kinematics_qva", [](Setup& x, int i) {
    forward_kinematics(x.model, *x.data, x.q[i], x.v[i], x.a[i]);
  });
  add(robot, s, "rnea", [](Setup& x, int i) { rnea(x.model, *x.data, x.q[i], x.v[i], x.a[i]); });
  add(robot, s, "nonlinear_effects",
      [](Setup& x, int i) { nonlinear_effects(x.model, *x.data, x.q[i], x.v[i]); });
  add(robot, s, "generalized_gravity",
      [](Setup& x, int i) { generalized_gravity(x.model, *x.data, x.q[i]); });
  add(robot, s, "crba", [](Setup& x, int i) { crba(x.model, *x.data, x.q[i]); });
  add(robot, s, "compute_joint_jacobians",
      [](Setup& x, int i) { compute_joint_jacobians(x.model, *x.data, x.q[i]); });
  add(robot, s, "center_of_mass", [](Setup& x, int i) {
    center_of_mass(x.model, *x.data, x.q[i]);
  });
  add(robot, s, "jacobian_center_of_mass",  // CoM + CoM Jacobian
      [](Setup& x, int i) { jacobian_center_of_mass(x.model, *x.data, x.q[i]); });
  add(robot, s, "center_of_mass_drift",
      [](Setup& x, int i) { center_of_mass_drift(x.model, *x.data, x.q[i], x.v[i]); });
  add(robot, s, "aba", [](Setup& x, int i) { aba(x.model, *x.data, x.q[i], x.v[i], x.a[i]); });
  add(robot, s, "crba+ltdl_factorize", [](Setup& x, int i) {
    crba(x.model, *x.data, x.q[i]);
    factorize_mass_matrix(x.model, *x.data);
  });
  {
    // The factorisation and solve alone, on a fixed M.
    auto fixed = make_setup(path, frame);
    crba(fixed->model, *fixed->data, fixed->q[0]);
    add(robot, fixed, "ltdl_factorize",
        [](Setup& x, int) { factorize_mass_matrix(x.model, *x.data); });
    factorize_mass_matrix(fixed->model, *fixed->data);
    add(robot, fixed, "ltdl_solve", [](Setup& x, int i) {
      x.data->tmp = x.a[i];
      solve_mass_matrix(x.model, *x.data, x.data->tmp);
    });
  }
  add(robot, s, "forward_dynamics_cholesky", [](Setup& x, int i) {
    forward_dynamics_cholesky(x.model, *x.data, x.q[i], x.v[i], x.a[i]);
  });
  add(robot, s, "centroidal_momentum_matrix", [](Setup& x, int i) {
    centroidal_momentum_matrix(x.model, *x.data, x.q[i], x.v[i]);
  });
  add(robot, s, "centroidal_momentum_drift", [](Setup& x, int i) {
    centroidal_momentum_drift(x.model, *x.data, x.q[i], x.v[i]);
  });
  add(robot, s, "frame_jacobian(sole, world_aligned)", [](Setup& x, int i) {
    static Eigen::MatrixXd J(6, x.model.nv);
    compute_frame_jacobian(x.model, *x.data, x.q[i], x.frame, ReferenceFrame::local_world_aligned, J);
  });
  add(robot, s, "frame_jacobian_drift(sole)", [](Setup& x, int i) {
    benchmark::DoNotOptimize(frame_jacobian_drift(x.model, *x.data, x.q[i], x.v[i], x.frame,
                                                  ReferenceFrame::local_world_aligned));
  });
  add(robot, s, "kinetic_energy",
      [](Setup& x, int i) { benchmark::DoNotOptimize(kinetic_energy(x.model, *x.data, x.q[i], x.v[i])); });
}

const int registered = [] {
  register_robot("hrp2_vsa", SOTVSA_SOURCE_DIR "/scripts/models/hrp2_vsa.urdf", "r_sole");
  register_robot("icub", SOTVSA_SOURCE_DIR "/tests/dynamics/models/icub.urdf", "r_sole");
  return 0;
}();

}  // namespace
