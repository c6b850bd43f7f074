// The SotTorqueSolver and TaskFeature entities in a graph with RobotDynamics on the
// HRP-2-sized model: the torque through the signals equals the math layer's for the same
// robot state and tasks; wiring of the wrong size is refused with both ends and sizes
// named; a failing solve holds a finite torque and raises `fault`; a running graph whose
// references change every tick allocates nothing.
#include "hrp2_standing.hpp"
#include "sot/math/capture_point_law.hpp"
#include "sot/math/constrained_inverse_dynamics.hpp"
#include "sot/math/linear_inverted_pendulum.hpp"
#include "random_systems.hpp"

#include "allocation_counter.hpp"
#include "error_of.hpp"

#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include <gtest/gtest.h>

#include <limits>

#include <cstdio>

namespace sotvsa::sot::test {
namespace {

using sotvsa::Value;

struct Graph {
  Hrp2Standing robot;  // the same state, through the math layer
  sotvsa::Graph g;
  sotvsa::Entity *dyn = nullptr, *sot = nullptr, *chest = nullptr;
  Eigen::Matrix3d R_ref;

  // constrained: the torque-rate level (docs/hqp.md sec. 6.14, on by default) only with
  // rate_level; off, the torque is the exact optimum of each tick's problem, which most
  // tests compare with the math layer (the level has its own tests below).
  explicit Graph(bool constrained = false, bool rate_level = false) {
    sotvsa::PluginLoader::instance().load("dynamics");
    sotvsa::PluginLoader::instance().load("sot");
    std::mt19937 rng(7);
    robot.v = random_vector(robot.nv, rng, 0.2);
    robot.update();
    R_ref = exp_so3(Eigen::Vector3d(0.0, 0.05, 0.02)) * robot.R_chest;

    dyn = &g.create("RobotDynamics", "robot");
    dyn->set_parameter("urdf", Value(hrp2_path()));
    g.set_constant(g.signal("robot.q"), Value(robot.q));
    g.set_constant(g.signal("robot.v"), Value(robot.v));
    for (const char* f : {"r_sole", "l_sole", "chest"}) dyn->call("add_frame", {Value(std::string(f))});

    sot = &g.create("SotTorqueSolver", "sot");
    sot->set_parameter("nv", Value(std::int64_t{robot.nv}));
    if (constrained) sot->set_parameter("constrained", Value(true));
    if (constrained && !rate_level) sot->set_parameter("torque_rate", Value(Eigen::VectorXd()));
    for (const char* f : {"r_sole", "l_sole"}) {
      sot->call("add_contact", {Value(std::string(f)), Value(std::int64_t{6})});
      if (constrained) g.plug(std::string("robot.") + f + "_placement", std::string("sot.") + f + "_placement");
      g.plug(std::string("robot.") + f + "_J", std::string("sot.") + f + "_J");
      g.plug(std::string("robot.") + f + "_dJv", std::string("sot.") + f + "_drift");
    }
    sot->call("add_task", {Value(std::string("com")), Value(std::int64_t{3})});
    sot->call("add_task", {Value(std::string("chest")), Value(std::int64_t{3})});
    sot->call("add_task", {Value(std::string("posture")), Value(std::int64_t{robot.na})});
    g.plug("robot.M", "sot.M");
    g.plug("robot.b", "sot.b");
    g.plug("robot.Jcom", "sot.com_J");
    g.plug("robot.com_drift", "sot.com_drift");
    g.set_constant(g.signal("sot.com_ddx_ref"), Value(Eigen::VectorXd(Eigen::Vector3d(0.2, -0.1, 0.5))));

    chest = &g.create("TaskFeature", "chest");
    chest->set_parameter("kind", Value(std::string("orientation")));
    chest->set_parameter("kp", Value(100.0));
    chest->set_parameter("kd", Value(20.0));
    g.plug("robot.chest_J", "chest.J");
    g.plug("robot.chest_dJv", "chest.drift");
    g.plug("robot.chest_placement", "chest.placement");
    g.set_constant(g.signal("chest.dq"), Value(robot.v));
    Eigen::MatrixXd T_ref = Eigen::MatrixXd::Identity(4, 4);
    T_ref.topLeftCorner<3, 3>() = R_ref;
    g.set_constant(g.signal("chest.placement_ref"), Value(T_ref));
    g.plug("chest.task_J", "sot.chest_J");
    g.plug("chest.task_drift", "sot.chest_drift");
    g.plug("chest.ddx_ref", "sot.chest_ddx_ref");

    g.set_constant(g.signal("sot.posture_J"), Value(robot.Jposture));
    const Eigen::VectorXd posture_ref = 25.0 * (robot.q_ref.tail(robot.na) - robot.q.tail(robot.na)) - 10.0 * robot.v.tail(robot.na);
    g.set_constant(g.signal("sot.posture_ddx_ref"), Value(posture_ref));
  }
  template <class T>
  T read(const std::string& s, sotvsa::Tick t = 0) {
    return std::get<T>(g.signal(s).value_at(t));
  }
};

// The CoM reference moves every tick: a Sine on z, concatenated under a constant (x, y).
void moving_com_reference(Graph& gr) {
  sotvsa::PluginLoader::instance().load("std");
  auto& sine = gr.g.create("Sine", "wave");
  sine.set_parameter("frequency", Value(5.0));
  gr.g.create("Concatenation", "com_ref");
  gr.g.set_constant(gr.g.signal("com_ref.a"), Value(Eigen::VectorXd(Eigen::Vector2d(0.1, 0.0))));
  gr.g.plug("wave.out", "com_ref.b");
  gr.g.plug("com_ref.out", "sot.com_ddx_ref");
}

// The constrained mode (docs/hqp.md sec. 6): the entity's torque is the math layer's for
// the same state, limits and cone; a running graph with a moving CoM reference and binding
// torque limits allocates nothing.
Eigen::VectorXd binding_limits(Graph& gr) {
  const Eigen::VectorXd tau = gr.read<Eigen::VectorXd>("sot.tau");
  Eigen::VectorXd limit(tau.size());
  for (Eigen::Index j = 0; j < tau.size(); ++j) limit(j) = std::max(5.0, 0.7 * std::abs(tau(j)));
  return limit;
}

// The graph's problem on the math layer: the soles, the CoM, chest (its task read from the
// graph at tick t) and posture tasks, friction mu.
void set_math_layer(ConstrainedInverseDynamics& id, Graph& gr, sotvsa::Tick t, double mu) {
  for (int s = 0; s < 2; ++s) {
    id.sole(s).J = gr.robot.Js.middleRows(6 * s, 6);
    id.sole(s).drift = gr.robot.as.segment<6>(6 * s);
    id.sole(s).R = gr.robot.data.oMf[static_cast<std::size_t>(s == 0 ? gr.robot.r_sole : gr.robot.l_sole)].R;
    id.sole(s).geometry.friction = mu;
  }
  id.task(0).J = gr.robot.Jcom;
  id.task(0).drift = gr.robot.com_drift;
  id.task(0).set_reference(Eigen::Vector3d(0.2, -0.1, 0.5));
  id.task(1).J = gr.read<Eigen::MatrixXd>("chest.task_J", t);
  id.task(1).drift = gr.read<Eigen::VectorXd>("chest.task_drift", t);
  id.task(1).set_reference(gr.read<Eigen::VectorXd>("chest.ddx_ref", t));
  id.task(2).J = gr.robot.Jposture;
  id.task(2).drift.setZero(gr.robot.na);
  id.task(2).set_reference(25.0 * (gr.robot.q_ref.tail(gr.robot.na) - gr.robot.q.tail(gr.robot.na)) -
                           10.0 * gr.robot.v.tail(gr.robot.na));
}

TEST(SotTorqueSolverEntity, ConstrainedTheTorqueEqualsTheMathLayerForTheSameState) {
  Graph gr(true);
  const Eigen::VectorXd limit = binding_limits(gr);
  gr.sot->set_parameter("torque_limit", Value(limit));
  gr.sot->set_parameter("friction", Value(0.4));
  const Eigen::VectorXd tau = gr.read<Eigen::VectorXd>("sot.tau", 1);
  EXPECT_EQ(gr.read<std::int64_t>("sot.status", 1), 0);
  EXPECT_GT(gr.read<std::int64_t>("sot.active_constraints", 1), 0);

  ConstrainedInverseDynamics id(gr.robot.nv, gr.robot.na, 2, {3, 3, gr.robot.na});
  set_math_layer(id, gr, 1, 0.4);
  id.torque_upper() = limit;
  id.torque_lower() = -limit;
  ASSERT_TRUE(id.solve(gr.robot.M, gr.robot.b));
  EXPECT_LT((tau - id.tau()).norm(), 1e-9 * (1.0 + id.tau().norm()));
  for (Eigen::Index j = 0; j < tau.size(); ++j) EXPECT_LE(std::abs(tau(j)), limit(j) + 1e-9) << "joint " << j;
  const std::string d = std::get<std::string>(*gr.sot->call("diagnosis", {}));
  EXPECT_NE(d.find("optimal; active constraints: "), std::string::npos) << d;
  EXPECT_NE(d.find("limit"), std::string::npos) << d;
}

TEST(SotTorqueSolverEntity, ConstrainedARunningGraphAllocatesNothing) {
  Graph gr(true);
  gr.sot->set_parameter("torque_limit", Value(binding_limits(gr)));
  moving_com_reference(gr);
  gr.g.add_sink(gr.g.signal("sot.tau"));
  gr.g.add_sink(gr.g.signal("sot.status"));
  gr.g.run(20);
  const std::int64_t before = gr.read<std::int64_t>("sot.solve", gr.g.now() - 1);
  EXPECT_EQ(sotvsa::test::allocations_during([&] { for (int i = 0; i < 200; ++i) gr.g.step(); }), 0);
  EXPECT_GE(gr.read<std::int64_t>("sot.solve", gr.g.now() - 1) - before, 200);
  EXPECT_EQ(gr.read<std::int64_t>("sot.status", gr.g.now() - 1), 0);
  EXPECT_GT(gr.read<std::int64_t>("sot.active_constraints", gr.g.now() - 1), 0);
}

// Time-varying torque bounds (docs/hqp.md sec. 6.12): torque_lower/upper bind as the math
// layer's bounds do, intersected with torque_limit; where the two do not overlap the bound
// is the reachable torque nearest the limit; a wrong size is a wiring error naming the
// input; NaN is an invalid input (fault, named); empty is none.
TEST(SotTorqueSolverEntity, ConstrainedTimeVaryingTorqueBoundsIntersectTheLimits) {
  Graph gr(true);
  const Eigen::VectorXd free_tau = gr.read<Eigen::VectorXd>("sot.tau", 1);
  const Eigen::Index na = free_tau.size();
  // a band 2 N m wide, 3 N m below the free torque on every joint: every joint binds
  Eigen::VectorXd lo = free_tau.array() - 5.0, hi = free_tau.array() - 3.0;
  Eigen::VectorXd limit = Eigen::VectorXd::Constant(na, std::numeric_limits<double>::infinity());
  limit(0) = std::abs(free_tau(0) - 4.0);                       // joint 0: the limit cuts the band
  limit(1) = std::max(std::abs(lo(1)), std::abs(hi(1))) + 50.0;  // joint 1: the limit is loose
  gr.sot->set_parameter("torque_limit", Value(limit));
  gr.g.set_constant(gr.g.signal("sot.torque_lower"), Value(lo));
  gr.g.set_constant(gr.g.signal("sot.torque_upper"), Value(hi));
  const Eigen::VectorXd tau = gr.read<Eigen::VectorXd>("sot.tau", 2);
  ASSERT_FALSE(gr.read<bool>("sot.fault", 2));
  const std::int64_t status = gr.read<std::int64_t>("sot.status", 2);
  ASSERT_EQ(status, 0);  // the bounds are feasible here
  for (Eigen::Index j = 0; j < na; ++j) {
    const double l = std::max(lo(j), -limit(j)), u = std::min(hi(j), limit(j));
    EXPECT_GE(tau(j), l - 1e-6) << "joint " << j;
    EXPECT_LE(tau(j), u + 1e-6) << "joint " << j;
  }
  // the same bounds on the math layer give the same torque (the intersection, nothing more)
  ConstrainedInverseDynamics id(gr.robot.nv, gr.robot.na, 2, {3, 3, gr.robot.na});
  set_math_layer(id, gr, 2, SoleGeometry{}.friction);
  id.torque_lower() = lo.cwiseMax(-limit);
  id.torque_upper() = hi.cwiseMin(limit);
  ASSERT_TRUE(id.solve(gr.robot.M, gr.robot.b));
  EXPECT_EQ(static_cast<std::int64_t>(id.status()), status);
  EXPECT_LT((tau - id.tau()).norm(), 1e-9 * (1.0 + id.tau().norm()));

  // a band wholly above the limit: the bound is the band's lower end (the reachable torque
  // nearest the limit), not the limit
  Eigen::VectorXd lo2 = lo, hi2 = hi;
  lo2(0) = limit(0) + 1.0;
  hi2(0) = limit(0) + 3.0;
  gr.g.set_constant(gr.g.signal("sot.torque_lower"), Value(lo2));
  gr.g.set_constant(gr.g.signal("sot.torque_upper"), Value(hi2));
  const Eigen::VectorXd tau2 = gr.read<Eigen::VectorXd>("sot.tau", 3);
  ASSERT_EQ(gr.read<std::int64_t>("sot.status", 3), 0);
  EXPECT_NEAR(tau2(0), limit(0) + 1.0, 1e-6);

  // empty: no bound (the free torque again, with the loose limits)
  gr.sot->set_parameter("torque_limit", Value(Eigen::VectorXd()));
  gr.g.set_constant(gr.g.signal("sot.torque_lower"), Value(Eigen::VectorXd()));
  gr.g.set_constant(gr.g.signal("sot.torque_upper"), Value(Eigen::VectorXd()));
  EXPECT_LT((gr.read<Eigen::VectorXd>("sot.tau", 4) - free_tau).norm(), 1e-8 * free_tau.norm());

  // NaN: fault, named; a wrong size: an error naming the input, both sizes and what to do
  Eigen::VectorXd nan_lo = lo;
  nan_lo(3) = std::numeric_limits<double>::quiet_NaN();
  gr.g.set_constant(gr.g.signal("sot.torque_lower"), Value(nan_lo));
  EXPECT_TRUE(gr.read<bool>("sot.fault", 5));
  const std::string d = std::get<std::string>(*gr.sot->call("diagnosis", {}));
  EXPECT_NE(d.find("sot.torque_lower has a NaN value"), std::string::npos) << d;
  gr.g.set_constant(gr.g.signal("sot.torque_lower"), Value(Eigen::VectorXd(Eigen::VectorXd::Zero(3))));
  try {
    gr.read<Eigen::VectorXd>("sot.tau", 6);
    ADD_FAILURE() << "a 3-value torque_lower was accepted";
  } catch (const std::exception& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("sot.torque_lower has 3 values, expected na = " + std::to_string(na)), std::string::npos) << m;
    EXPECT_NE(m.find("VsaActuatorArray.torque_lower"), std::string::npos) << m;
  }
}

// torque_bounds_yield: bounds that the cones cannot meet (400 N per sole with 1 N m per
// joint, test_constrained_id's infeasible case) give the least-violating torque and
// status 1 without it; with it, the solve without them (the same torque as with no bounds
// at all), status 0, torque_bounds_dropped and the diagnosis saying so.
TEST(SotTorqueSolverEntity, ConstrainedTorqueBoundsYieldToTheCones) {
  Graph gr(true);
  gr.sot->set_parameter("min_normal_force", Value(400.0));
  const Eigen::VectorXd unbounded = gr.read<Eigen::VectorXd>("sot.tau", 1);
  ASSERT_EQ(gr.read<std::int64_t>("sot.status", 1), 0);
  const Eigen::Index na = unbounded.size();
  gr.g.set_constant(gr.g.signal("sot.torque_lower"), Value(Eigen::VectorXd(Eigen::VectorXd::Constant(na, -1.0))));
  gr.g.set_constant(gr.g.signal("sot.torque_upper"), Value(Eigen::VectorXd(Eigen::VectorXd::Constant(na, 1.0))));
  EXPECT_EQ(gr.read<std::int64_t>("sot.status", 2), 1);
  EXPECT_FALSE(gr.read<bool>("sot.torque_bounds_dropped", 2));
  gr.sot->set_parameter("torque_bounds_yield", Value(true));
  const Eigen::VectorXd tau = gr.read<Eigen::VectorXd>("sot.tau", 3);
  EXPECT_EQ(gr.read<std::int64_t>("sot.status", 3), 0);
  EXPECT_TRUE(gr.read<bool>("sot.torque_bounds_dropped", 3));
  EXPECT_LT((tau - unbounded).norm(), 1e-8 * unbounded.norm());
  const std::string d = std::get<std::string>(*gr.sot->call("diagnosis", {}));
  EXPECT_NE(d.find("solved again without torque_lower/upper"), std::string::npos) << d;
  // bounds that hold with the cones are kept
  gr.g.set_constant(gr.g.signal("sot.torque_lower"), Value(Eigen::VectorXd(unbounded.array() - 1.0)));
  gr.g.set_constant(gr.g.signal("sot.torque_upper"), Value(Eigen::VectorXd(unbounded.array() + 1.0)));
  EXPECT_EQ(gr.read<std::int64_t>("sot.status", 4), 0);
  EXPECT_FALSE(gr.read<bool>("sot.torque_bounds_dropped", 4));
}

// A running graph with time-varying bounds allocates nothing, also when every solve is
// made twice (the bounds yield to the cones at every tick).
TEST(SotTorqueSolverEntity, ConstrainedTimeVaryingBoundsAndTheirYieldAllocateNothing) {
  Graph gr(true);
  moving_com_reference(gr);
  gr.g.add_sink(gr.g.signal("sot.tau"));
  gr.g.add_sink(gr.g.signal("sot.status"));
  gr.g.add_sink(gr.g.signal("sot.torque_bounds_dropped"));
  const Eigen::VectorXd tau = gr.read<Eigen::VectorXd>("sot.tau", 0);
  gr.sot->set_parameter("torque_bounds_yield", Value(true));
  for (const bool infeasible : {false, true}) {
    if (infeasible) {
      gr.sot->set_parameter("min_normal_force", Value(400.0));
      gr.g.set_constant(gr.g.signal("sot.torque_lower"), Value(Eigen::VectorXd(Eigen::VectorXd::Constant(tau.size(), -1.0))));
      gr.g.set_constant(gr.g.signal("sot.torque_upper"), Value(Eigen::VectorXd(Eigen::VectorXd::Constant(tau.size(), 1.0))));
    } else {
      gr.g.set_constant(gr.g.signal("sot.torque_lower"), Value(Eigen::VectorXd(tau.array() - 1.0)));
      gr.g.set_constant(gr.g.signal("sot.torque_upper"), Value(Eigen::VectorXd(tau.array() + 1.0)));
    }
    gr.g.run(20);
    EXPECT_EQ(sotvsa::test::allocations_during([&] { for (int i = 0; i < 100; ++i) gr.g.step(); }), 0)
        << (infeasible ? "yielding" : "binding");
    EXPECT_EQ(gr.read<bool>("sot.torque_bounds_dropped", gr.g.now() - 1), infeasible);
    EXPECT_EQ(gr.read<std::int64_t>("sot.status", gr.g.now() - 1), 0);
  }
}

// The take-off's two pieces (docs/hqp.md sec. 6.11). <sole>_max_normal_force bounds the
// sole's f_z in the solve (checked on the entity's f: R' f, R from the sole's placement);
// below 0 it is 0 (the sole carries nothing); NaN is an invalid input (fault, named).
TEST(SotTorqueSolverEntity, ConstrainedASolesNormalForceBoundHolds) {
  Graph gr(true);
  const Eigen::VectorXd f_free = gr.read<Eigen::VectorXd>("sot.f", 1);
  const Eigen::Matrix3d R = gr.robot.data.oMf[static_cast<std::size_t>(gr.robot.r_sole)].R;
  const double fz_free = (R.transpose() * f_free.head<3>()).z();
  ASSERT_GT(fz_free, 100.0);
  for (const double bound : {0.5 * fz_free, -10.0}) {
    gr.g.set_constant(gr.g.signal("sot.r_sole_max_normal_force"), Value(Eigen::VectorXd(Eigen::VectorXd::Constant(1, bound))));
    const Eigen::VectorXd f = gr.read<Eigen::VectorXd>("sot.f", 2);
    EXPECT_FALSE(gr.read<bool>("sot.fault", 2));
    EXPECT_EQ(gr.read<std::int64_t>("sot.status", 2), 0);
    const double fz = (R.transpose() * f.head<3>()).z();
    EXPECT_LE(fz, std::max(bound, 0.0) + 1e-6) << "bound " << bound;
    if (bound < 0) EXPECT_LT(f.head<6>().norm(), 1e-6) << "a bound below 0 is 0: the sole carries nothing";
    else EXPECT_NEAR(fz, bound, 1e-6) << "the bound binds";
  }
  gr.g.set_constant(gr.g.signal("sot.r_sole_max_normal_force"),
                    Value(Eigen::VectorXd(Eigen::VectorXd::Constant(1, std::numeric_limits<double>::quiet_NaN()))));
  EXPECT_TRUE(gr.read<bool>("sot.fault", 3));
  const std::string d = std::get<std::string>(*gr.sot->call("diagnosis", {}));
  EXPECT_NE(d.find("sot.r_sole_max_normal_force has a NaN value"), std::string::npos) << d;
}

// blend(T): from the call on, tau goes from its value then (tau_0) to the solve's (tau_1,
// here the released soles' solve without the CoM task, constant for a constant state) as the closed form
// tau_0 + s (tau_1 - tau_0), s = 3 u^2 - 2 u^3, u = (t - t_b) dt / T from the first solve
// after the call (t_b); qdd stays the solve's; after T, tau is the solve's. In both modes,
// and a running graph in a blend allocates nothing.
TEST(SotTorqueSolverEntity, ABlendGoesFromTheTorqueBeforeToTheSolvesAsASmoothstep) {
  for (const bool constrained : {false, true}) {
    Graph gr(constrained);
    const Eigen::VectorXd tau0 = gr.read<Eigen::VectorXd>("sot.tau", 1);
    const double T = 0.002, dt = gr.g.dt();  // 20 ticks
    gr.sot->call("blend", {Value(T)});
    gr.sot->set_parameter("r_sole_active", Value(false));
    gr.sot->set_parameter("l_sole_active", Value(false));
    gr.sot->set_parameter("com_active", Value(false));  // as in a flight: no torque moves the CoM
    const sotvsa::Tick t_b = 2;
    std::vector<Eigen::VectorXd> blended;
    for (sotvsa::Tick t = t_b; t <= t_b + 30; ++t) blended.push_back(gr.read<Eigen::VectorXd>("sot.tau", t));
    const Eigen::VectorXd tau1 = blended.back();
    EXPECT_GT((tau1 - tau0).norm(), 10.0) << "the release changes the torque (else the test shows nothing)";
    double largest_step = 0.0;
    for (std::size_t k = 0; k < blended.size(); ++k) {
      const double u = std::min(1.0, static_cast<double>(k) * dt / T);
      const double s = u * u * (3.0 - 2.0 * u);
      const Eigen::VectorXd expected = tau0 + s * (tau1 - tau0);
      EXPECT_LT((blended[k] - expected).norm(), 1e-9 * (1.0 + tau1.norm())) << "tick " << k << " of the blend";
      if (k > 0) largest_step = std::max(largest_step, (blended[k] - blended[k - 1]).norm());
    }
    // the smoothstep's steepest tick: 1.5 dt / T of the whole change
    EXPECT_LT(largest_step, 1.5 * dt / T * (tau1 - tau0).norm() * (1.0 + 1e-9));
    EXPECT_EQ(gr.read<bool>("sot.fault", t_b + 30), false);
    std::printf("%s: blend over %d ticks, largest tick change %.2f N m of a %.2f N m switch\n",
                constrained ? "constrained" : "equality", static_cast<int>(T / dt + 0.5), largest_step,
                (tau1 - tau0).norm());
    EXPECT_THROW(gr.sot->call("blend", {Value(-1.0)}), std::exception);
    // running, inside a blend: no allocation
    gr.g.add_sink(gr.g.signal("sot.tau"));
    gr.g.run(5);
    gr.sot->call("blend", {Value(0.01)});
    EXPECT_EQ(sotvsa::test::allocations_during([&] { for (int i = 0; i < 50; ++i) gr.g.step(); }), 0);
  }
}

using sotvsa::test::error_of;

// The torque-rate level is the constrained mode's default (torque_rate 9400 N m/s): torque
// limits switched on in one tick change the active set, and the torque is the math layer's
// with torque_step = 9400 dt from the last tick's (its second, rate-bounded solve), each
// joint within that step or beyond it only where the limits force it (the limits hold);
// the outputs and the diagnosis say so; off ({}) is the exact optimum; the parameters'
// errors name the value; a running graph whose active set keeps changing allocates nothing.
TEST(SotTorqueSolverEntity, ConstrainedTheTorqueRateLevelIsOnByDefault) {
  Graph gr(true, true);
  EXPECT_NEAR(std::get<Eigen::VectorXd>(gr.sot->get_parameter("torque_rate"))(0), 9400.0, 0.0);
  const double step = 9400.0 * gr.g.dt();
  const Eigen::VectorXd free_tau = gr.read<Eigen::VectorXd>("sot.tau", 1);
  const Eigen::VectorXd limit = binding_limits(gr);
  gr.sot->set_parameter("torque_limit", Value(limit));
  const Eigen::VectorXd tau = gr.read<Eigen::VectorXd>("sot.tau", 2);
  EXPECT_TRUE(gr.read<bool>("sot.torque_rate_engaged", 2));
  EXPECT_GT(gr.read<std::int64_t>("sot.torque_rate_binding", 2), 0);
  EXPECT_EQ(gr.read<std::int64_t>("sot.active_set_changes", 2), 1);
  ConstrainedInverseDynamics id(gr.robot.nv, gr.robot.na, 2, {3, 3, gr.robot.na});
  set_math_layer(id, gr, 1, SoleGeometry{}.friction);
  id.torque_step().setConstant(step);
  ASSERT_TRUE(id.solve(gr.robot.M, gr.robot.b));
  EXPECT_LT((id.tau() - free_tau).norm(), 1e-9 * (1.0 + free_tau.norm()));
  id.torque_upper() = limit;
  id.torque_lower() = -limit;
  ASSERT_TRUE(id.solve(gr.robot.M, gr.robot.b));
  ASSERT_TRUE(id.rate_engaged());
  EXPECT_LT((tau - id.tau()).norm(), 1e-9 * (1.0 + id.tau().norm()));
  for (Eigen::Index j = 0; j < tau.size(); ++j) {
    EXPECT_LE(std::abs(tau(j)), limit(j) + 1e-9) << "joint " << j;
    if (std::abs(std::abs(tau(j)) - limit(j)) > 1e-6) {  // not held at its limit: within the step
      EXPECT_LE(std::abs(tau(j) - free_tau(j)), step + 1e-9) << "joint " << j;
    }
  }
  const std::string d = std::get<std::string>(*gr.sot->call("diagnosis", {}));
  EXPECT_NE(d.find("at +torque_rate"), std::string::npos) << d;
  // off: the exact optimum of the tick's problem
  gr.sot->set_parameter("torque_rate", Value(Eigen::VectorXd()));
  ConstrainedInverseDynamics exact(gr.robot.nv, gr.robot.na, 2, {3, 3, gr.robot.na});
  set_math_layer(exact, gr, 3, SoleGeometry{}.friction);
  exact.torque_upper() = limit;
  exact.torque_lower() = -limit;
  ASSERT_TRUE(exact.solve(gr.robot.M, gr.robot.b));
  EXPECT_LT((gr.read<Eigen::VectorXd>("sot.tau", 3) - exact.tau()).norm(), 1e-9 * (1.0 + exact.tau().norm()));
  EXPECT_FALSE(gr.read<bool>("sot.torque_rate_engaged", 3));
  // errors: what, where, what to do
  EXPECT_NE(error_of([&] { gr.sot->set_parameter("torque_rate", Value(Eigen::VectorXd(Eigen::Vector2d(1.0, 2.0)))); })
                .find("torque_rate has 2 values, expected 1 or na = " + std::to_string(gr.robot.na)),
            std::string::npos);
  EXPECT_NE(error_of([&] { gr.sot->set_parameter("torque_rate", Value(Eigen::VectorXd(Eigen::VectorXd::Zero(1)))); })
                .find("torque_rate[1] must be > 0"),
            std::string::npos);
  EXPECT_NE(error_of([&] { gr.sot->set_parameter("torque_rate_trigger", Value(std::string("sometimes"))); })
                .find("torque_rate_trigger must be \"on_change\" or \"always\", got \"sometimes\""),
            std::string::npos);
  // running with the level on, both triggers: a moving CoM reference against binding limits
  gr.sot->set_parameter("torque_rate", Value(Eigen::VectorXd(Eigen::VectorXd::Constant(1, 2000.0))));
  moving_com_reference(gr);
  gr.g.entity("wave").set_parameter("amplitude", Value(4.0));  // limits enter and leave the active set
  gr.g.entity("wave").set_parameter("frequency", Value(20.0));
  gr.g.add_sink(gr.g.signal("sot.tau"));
  gr.g.add_sink(gr.g.signal("sot.torque_rate_engaged"));
  for (const char* trigger : {"on_change", "always"}) {
    gr.sot->set_parameter("torque_rate_trigger", Value(std::string(trigger)));
    gr.g.run(20);
    const std::int64_t changes = gr.read<std::int64_t>("sot.active_set_changes", gr.g.now() - 1);
    EXPECT_EQ(sotvsa::test::allocations_during([&] { for (int i = 0; i < 200; ++i) gr.g.step(); }), 0) << trigger;
    EXPECT_GT(gr.read<std::int64_t>("sot.active_set_changes", gr.g.now() - 1), changes) << trigger;
    EXPECT_FALSE(gr.read<bool>("sot.fault", gr.g.now() - 1)) << trigger;
  }
}

TEST(SotTorqueSolverEntity, TheTorqueEqualsTheMathLayerForTheSameState) {
  Graph gr;
  WholeBodyInverseDynamics id(gr.robot.nv, gr.robot.na, 12, {3, 3, gr.robot.na});
  gr.robot.fill_tasks(id, Eigen::Vector3d(0.2, -0.1, 0.5), gr.R_ref);
  ASSERT_TRUE(id.solve(gr.robot.M, gr.robot.b, gr.robot.Js, gr.robot.as));
  const Eigen::VectorXd tau = gr.read<Eigen::VectorXd>("sot.tau");
  ASSERT_EQ(tau.size(), gr.robot.na);
  EXPECT_LT((tau - id.tau()).norm(), 1e-10 * (1 + id.tau().norm()));
  EXPECT_LT((gr.read<Eigen::VectorXd>("sot.qdd") - id.qdd()).norm(), 1e-10 * (1 + id.qdd().norm()));
  EXPECT_LT((gr.read<Eigen::VectorXd>("sot.f") - id.contact_force()).norm(), 1e-10 * (1 + id.contact_force().norm()));
  EXPECT_LT((gr.read<Eigen::VectorXd>("sot.com_ddx") - Eigen::Vector3d(0.2, -0.1, 0.5)).norm(), 1e-9);
  EXPECT_LT(gr.read<double>("sot.chest_residual"), 1e-9);
  EXPECT_NEAR(gr.read<double>("sot.posture_residual"), id.residual_norm(2), 1e-9 * (1 + id.residual_norm(2)));
  EXPECT_FALSE(gr.read<bool>("sot.fault"));
  EXPECT_EQ(std::get<std::string>(*gr.sot->call("tasks", {})), "com chest posture");
}

TEST(SotTorqueSolverEntity, DampingAndMetricAreParametersThatTakeEffectAtOnce) {
  Graph gr;
  const Eigen::VectorXd tau0 = gr.read<Eigen::VectorXd>("sot.tau");
  gr.sot->set_parameter("posture_damping", Value(1.0));
  const Eigen::VectorXd tau1 = gr.read<Eigen::VectorXd>("sot.tau");
  EXPECT_GT((tau1 - tau0).norm(), 1e-6);
  EXPECT_LT((gr.read<Eigen::VectorXd>("sot.com_ddx") - Eigen::Vector3d(0.2, -0.1, 0.5)).norm(), 1e-9);
  gr.sot->set_parameter("metric", Value(std::string("support_consistent")));
  EXPECT_LT((gr.read<Eigen::VectorXd>("sot.com_ddx") - Eigen::Vector3d(0.2, -0.1, 0.5)).norm(), 1e-9);
  EXPECT_NE(error_of([&] { gr.sot->set_parameter("metric", Value(std::string("nearest"))); }).find("moore_penrose"),
            std::string::npos);
  EXPECT_NE(error_of([&] { gr.sot->set_parameter("posture_damping", Value(-1.0)); }).find(">= 0"), std::string::npos);
}

// <contact>_active = false releases a support (a jump's flight, one foot lifted): the
// entity's torque is then the math layer's with only the remaining supports (one foot:
// 6 rows; none: a free-floating robot), the released rows of f are 0, and switching it
// back on gives the double-support torque again.
TEST(SotTorqueSolverEntity, AReleasedContactConstrainsNothingAndCanBeRestored) {
  Graph gr;
  const Eigen::VectorXd both = gr.read<Eigen::VectorXd>("sot.tau");
  EXPECT_TRUE(std::get<bool>(gr.sot->get_parameter("l_sole_active")));
  gr.sot->set_parameter("l_sole_active", Value(false));
  {
    WholeBodyInverseDynamics id(gr.robot.nv, gr.robot.na, 6, {3, 3, gr.robot.na});
    gr.robot.fill_tasks(id, Eigen::Vector3d(0.2, -0.1, 0.5), gr.R_ref);
    ASSERT_TRUE(id.solve(gr.robot.M, gr.robot.b, gr.robot.Js.topRows(6), gr.robot.as.head(6)));
    const Eigen::VectorXd tau = gr.read<Eigen::VectorXd>("sot.tau");
    const Eigen::VectorXd f = gr.read<Eigen::VectorXd>("sot.f");
    EXPECT_LT((tau - id.tau()).norm(), 1e-9 * (1 + id.tau().norm())) << (tau - id.tau()).norm();
    EXPECT_LT((f.head(6) - id.contact_force()).norm(), 1e-9 * (1 + id.contact_force().norm()));
    EXPECT_EQ(f.tail(6).norm(), 0.0);
    EXPECT_GT((tau - both).norm(), 1e-3);
    EXPECT_LT((gr.read<Eigen::VectorXd>("sot.com_ddx") - Eigen::Vector3d(0.2, -0.1, 0.5)).norm(), 1e-8);
  }
  gr.sot->set_parameter("r_sole_active", Value(false));
  {
    WholeBodyInverseDynamics id(gr.robot.nv, gr.robot.na, 0, {3, 3, gr.robot.na});
    gr.robot.fill_tasks(id, Eigen::Vector3d(0.2, -0.1, 0.5), gr.R_ref);
    ASSERT_TRUE(id.solve(gr.robot.M, gr.robot.b, Eigen::MatrixXd(0, gr.robot.nv), Eigen::VectorXd(0)));
    EXPECT_EQ(gr.read<Eigen::VectorXd>("sot.f").norm(), 0.0);
    EXPECT_FALSE(gr.read<bool>("sot.fault"));
    // In flight no torque moves the CoM: G = Jcom B is rounding noise, which the absolute
    // rank threshold (relative to |G| itself) inverts into an absurd torque.
    std::printf("no support, CoM task kept: |G_com| = %.1e, |tau| = %.1e N m\n",
                (gr.robot.Jcom * id.contact().B()).norm(), gr.read<Eigen::VectorXd>("sot.tau").norm());
  }
  // ... and should be dropped: with com_active = false the torque is the hierarchy of the
  // chest and posture tasks alone, and the CoM acceleration is gravity's.
  gr.sot->set_parameter("com_active", Value(false));
  {
    WholeBodyInverseDynamics id(gr.robot.nv, gr.robot.na, 0, {3, gr.robot.na});
    WholeBodyInverseDynamics full(gr.robot.nv, gr.robot.na, 0, {3, 3, gr.robot.na});
    gr.robot.fill_tasks(full, Eigen::Vector3d::Zero(), gr.R_ref);
    for (int i = 0; i < 2; ++i) id.task(i) = full.task(i + 1);
    ASSERT_TRUE(id.solve(gr.robot.M, gr.robot.b, Eigen::MatrixXd(0, gr.robot.nv), Eigen::VectorXd(0)));
    const Eigen::VectorXd tau = gr.read<Eigen::VectorXd>("sot.tau");
    EXPECT_LT((tau - id.tau()).norm(), 1e-9 * (1 + id.tau().norm())) << (tau - id.tau()).norm();
    EXPECT_LT(tau.norm(), 1e4);
    const Eigen::VectorXd qdd = gr.read<Eigen::VectorXd>("sot.qdd");
    EXPECT_LT((gr.robot.Jcom * qdd + gr.robot.com_drift - Eigen::Vector3d(0, 0, -9.81)).norm(), 1e-6);
  }
  gr.sot->set_parameter("com_active", Value(true));
  gr.sot->set_parameter("r_sole_active", Value(true));
  gr.sot->set_parameter("l_sole_active", Value(true));
  EXPECT_LT((gr.read<Eigen::VectorXd>("sot.tau") - both).norm(), 1e-12 * (1 + both.norm()));
  EXPECT_NE(error_of([&] { gr.sot->set_parameter("l_sole_active", Value(std::string("no"))); }).find("l_sole_active"),
            std::string::npos);
}

TEST(SotTorqueSolverEntity, WiringOfTheWrongSizeSaysWhichSignalAndBothSizes) {
  Graph gr;
  const std::string plug = error_of([&] { gr.g.plug("robot.r_sole_J", "sot.com_J"); });
  EXPECT_NE(plug.find("robot.r_sole_J"), std::string::npos) << plug;
  EXPECT_NE(plug.find("sot.com_J"), std::string::npos) << plug;
  EXPECT_NE(plug.find("6x36"), std::string::npos) << plug;
  EXPECT_NE(plug.find("3x36"), std::string::npos) << plug;
  const std::string constant =
      error_of([&] { gr.g.set_constant(gr.g.signal("sot.com_ddx_ref"), Value(Eigen::VectorXd(Eigen::VectorXd::Zero(4)))); });
  EXPECT_NE(constant.find("sot.com_ddx_ref"), std::string::npos) << constant;
  // a source whose size is known only when it runs: the kernel's check when the solve
  // reads it names both ends and both sizes
  gr.chest->set_parameter("kind", Value(std::string("frame")));  // 6 rows into a 3-row task
  const std::string tick = error_of([&] { gr.read<Eigen::VectorXd>("sot.tau", 1); });
  EXPECT_NE(tick.find("chest.task_J gives a matrix[6x36] but sot.chest_J needs a matrix[3x36]"), std::string::npos)
      << tick;
}

TEST(SotTorqueSolverEntity, ConfigurationErrorsSayWhatToDo) {
  sotvsa::PluginLoader::instance().load("sot");
  sotvsa::Graph g;
  auto& s = g.create("SotTorqueSolver", "sot");
  EXPECT_NE(error_of([&] { s.call("add_task", {Value(std::string("com")), Value(std::int64_t{3})}); }).find("nv is not set"),
            std::string::npos);
  s.set_parameter("nv", Value(std::int64_t{36}));
  s.call("add_task", {Value(std::string("com")), Value(std::int64_t{3})});
  EXPECT_NE(error_of([&] { s.call("add_task", {Value(std::string("com")), Value(std::int64_t{3})}); }).find("already a task"),
            std::string::npos);
  EXPECT_NE(error_of([&] { s.call("add_task", {Value(std::string("x")), Value(std::int64_t{0})}); }).find(">= 1 row, got 0"),
            std::string::npos);
  EXPECT_NE(error_of([&] { s.set_parameter("nv", Value(std::int64_t{30})); }).find("cannot change"), std::string::npos);
  // an infinite threshold or damping is refused, naming the parameter and the value
  for (const char* p : {"rank_threshold", "com_damping", "com_damping_max", "com_damping_threshold"}) {
    const std::string msg = error_of([&] { s.set_parameter(p, Value(std::numeric_limits<double>::infinity())); });
    EXPECT_NE(msg.find(std::string("cannot set sot.") + p + " to inf"), std::string::npos) << msg;
  }
}

TEST(SotTorqueSolverEntity, AFailingSolveHoldsTheLastTorqueAndRaisesFault) {
  Graph gr;
  const Eigen::VectorXd good = gr.read<Eigen::VectorXd>("sot.tau");
  Eigen::MatrixXd bad = gr.robot.M;
  bad(0, 0) = -1.0;  // not positive definite
  gr.g.set_constant(gr.g.signal("sot.M"), Value(bad));
  EXPECT_TRUE(gr.read<bool>("sot.fault"));
  EXPECT_EQ(gr.read<Eigen::VectorXd>("sot.tau"), good);
  const auto diagnosis = [&] { return std::get<std::string>(*gr.sot->call("diagnosis", {})); };
  EXPECT_NE(diagnosis().find("contact-consistent dynamics: M is not positive definite"), std::string::npos)
      << diagnosis();
  // A non-finite input is named; a good solve again says ok.
  gr.g.set_constant(gr.g.signal("sot.M"), Value(gr.robot.M));
  gr.g.set_constant(gr.g.signal("sot.com_ddx_ref"),
                    Value(Eigen::VectorXd(Eigen::Vector3d(0, std::numeric_limits<double>::quiet_NaN(), 0))));
  EXPECT_TRUE(gr.read<bool>("sot.fault"));
  EXPECT_NE(diagnosis().find("sot.com_ddx_ref has a non-finite value"), std::string::npos) << diagnosis();
  gr.g.set_constant(gr.g.signal("sot.com_ddx_ref"), Value(Eigen::VectorXd(Eigen::Vector3d::Zero())));
  EXPECT_FALSE(gr.read<bool>("sot.fault"));
  EXPECT_EQ(diagnosis(), "ok");
}

TEST(SotTorqueSolverEntity, ARunningGraphWithChangingReferencesAllocatesNothing) {
  Graph gr;
  moving_com_reference(gr);
  gr.g.add_sink(gr.g.signal("sot.tau"));
  gr.g.add_sink(gr.g.signal("sot.com_residual"));
  gr.g.run(20);  // warm-up: first solves size the outputs
  const std::int64_t before = gr.read<std::int64_t>("sot.solve", gr.g.now() - 1);
  EXPECT_EQ(sotvsa::test::allocations_during([&] { for (int i = 0; i < 200; ++i) gr.g.step(); }), 0);
  EXPECT_GE(gr.read<std::int64_t>("sot.solve", gr.g.now() - 1) - before, 200);  // it did solve every tick
  EXPECT_LT(gr.read<double>("sot.com_residual", gr.g.now() - 1), 1e-9);
}

TEST(TaskFeatureEntity, AVectorFeatureGivesThePdAccelerationAndPassesItsJacobianThrough) {
  sotvsa::PluginLoader::instance().load("sot");
  sotvsa::Graph g;
  auto& f = g.create("TaskFeature", "f");
  f.set_parameter("kp", Value(50.0));
  f.set_parameter("kd", Value(7.0));
  std::mt19937 rng(3);
  const Eigen::MatrixXd J = random_matrix(4, 8, rng);
  const Eigen::VectorXd drift = random_vector(4, rng), dq = random_vector(8, rng), p = random_vector(4, rng),
                        p_ref = random_vector(4, rng), v_ref = random_vector(4, rng), a_ref = random_vector(4, rng);
  g.set_constant(g.signal("f.J"), Value(J));
  g.set_constant(g.signal("f.drift"), Value(drift));
  g.set_constant(g.signal("f.dq"), Value(dq));
  g.set_constant(g.signal("f.p"), Value(p));
  g.set_constant(g.signal("f.p_ref"), Value(p_ref));
  g.set_constant(g.signal("f.v_ref"), Value(v_ref));
  g.set_constant(g.signal("f.a_ref"), Value(a_ref));
  auto read = [&](const std::string& s) { return g.signal(s).value_at(0); };
  const Eigen::VectorXd expected = a_ref + 50.0 * (p_ref - p) + 7.0 * (v_ref - J * dq);
  EXPECT_LT((std::get<Eigen::VectorXd>(read("f.ddx_ref")) - expected).norm(), 1e-12 * (1 + expected.norm()));
  EXPECT_EQ(std::get<Eigen::MatrixXd>(read("f.task_J")), J);
  EXPECT_EQ(std::get<Eigen::VectorXd>(read("f.task_drift")), drift);
  // v_ref and a_ref are optional: empty means zero
  g.set_constant(g.signal("f.v_ref"), Value(Eigen::VectorXd()));
  g.set_constant(g.signal("f.a_ref"), Value(Eigen::VectorXd()));
  const Eigen::VectorXd pd = 50.0 * (p_ref - p) - 7.0 * J * dq;
  EXPECT_LT((std::get<Eigen::VectorXd>(read("f.ddx_ref")) - pd).norm(), 1e-12 * (1 + pd.norm()));
  // a measurement of the wrong size is named with both sizes
  g.set_constant(g.signal("f.p"), Value(Eigen::VectorXd(Eigen::VectorXd::Zero(2))));
  const std::string e = error_of([&] { read("f.ddx_ref"); });
  EXPECT_NE(e.find("f.p has 2 rows, expected 4"), std::string::npos) << e;
}

TEST(TaskFeatureEntity, APositionFeatureUsesTheLinearRowsAndThePlacements) {
  sotvsa::PluginLoader::instance().load("sot");
  sotvsa::Graph g;
  auto& f = g.create("TaskFeature", "f");
  f.set_parameter("kind", Value(std::string("position")));
  std::mt19937 rng(4);
  const Eigen::MatrixXd J = random_matrix(6, 8, rng);
  const Eigen::VectorXd drift = random_vector(6, rng), dq = random_vector(8, rng);
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(4, 4), T_ref = Eigen::MatrixXd::Identity(4, 4);
  T.topLeftCorner<3, 3>() = exp_so3(Eigen::Vector3d(0.3, 0.1, -0.2));
  T.topRightCorner<3, 1>() = Eigen::Vector3d(0.1, 0.2, 0.3);
  T_ref.topRightCorner<3, 1>() = Eigen::Vector3d(0.0, 0.25, 0.5);
  g.set_constant(g.signal("f.J"), Value(J));
  g.set_constant(g.signal("f.drift"), Value(drift));
  g.set_constant(g.signal("f.dq"), Value(dq));
  g.set_constant(g.signal("f.placement"), Value(T));
  g.set_constant(g.signal("f.placement_ref"), Value(T_ref));
  const Eigen::VectorXd expected = 100.0 * Eigen::Vector3d(-0.1, 0.05, 0.2) - 20.0 * J.topRows(3) * dq;
  EXPECT_LT((std::get<Eigen::VectorXd>(g.signal("f.ddx_ref").value_at(0)) - expected).norm(), 1e-12 * (1 + expected.norm()));
  EXPECT_EQ(std::get<Eigen::MatrixXd>(g.signal("f.task_J").value_at(0)), Eigen::MatrixXd(J.topRows(3)));
  EXPECT_EQ(std::get<Eigen::VectorXd>(g.signal("f.task_drift").value_at(0)), Eigen::VectorXd(drift.head(3)));
}


// CapturePointCom: the CoM acceleration through the signals is the math layer's
// (capture_point_com_acceleration) for c' = J dq, its push_bound command is the LIP's, and
// a running graph whose state moves every tick allocates nothing.
TEST(CapturePointComEntity, TheAccelerationIsTheMathLayersAndARunningGraphAllocatesNothing) {
  sotvsa::PluginLoader::instance().load("sot");
  sotvsa::PluginLoader::instance().load("std");
  sotvsa::Graph g;
  auto& cp = g.create("CapturePointCom", "cp");
  cp.set_parameter("com_height", Value(0.817));
  cp.set_parameter("gain", Value(8.0));
  cp.set_parameter("support", Value(Eigen::VectorXd((Eigen::VectorXd(4) << -0.07, 0.12, -0.09, 0.09).finished())));
  std::mt19937 rng(5);
  const Eigen::MatrixXd J = random_matrix(3, 8, rng);
  const Eigen::Vector3d c(0.02, 0.01, 0.81), c_ref(0.02, 0.0, 0.817);
  g.set_constant(g.signal("cp.J"), Value(J));
  g.set_constant(g.signal("cp.com_ref"), Value(Eigen::VectorXd(c_ref)));
  CapturePointLaw law;
  law.omega = std::sqrt(9.81 / 0.817);
  law.gain = 8.0;
  law.support_min = Eigen::Vector2d(-0.07, -0.09);
  law.support_max = Eigen::Vector2d(0.12, 0.09);
  for (double speed : {0.0, 0.05, 1.0}) {  // inside, and clamped onto the edge
    const Eigen::VectorXd dq = speed * random_vector(8, rng);
    g.set_constant(g.signal("cp.com"), Value(Eigen::VectorXd(c)));
    g.set_constant(g.signal("cp.dq"), Value(dq));
    CapturePointCommand expected;
    capture_point_com_acceleration(law, c, J * dq, c_ref, expected);
    const auto ddx = std::get<Eigen::VectorXd>(g.signal("cp.ddx_ref").value_at(0));
    EXPECT_LT((ddx - expected.ddc).norm(), 1e-12 * (1 + expected.ddc.norm())) << "speed " << speed;
    EXPECT_EQ(std::get<bool>(g.signal("cp.saturated").value_at(0)), expected.saturated);
    EXPECT_LT((std::get<Eigen::VectorXd>(g.signal("cp.cop").value_at(0)) - expected.cop).norm(), 1e-15);
  }
  EXPECT_NEAR(std::get<double>(*cp.call("push_bound", {Value(58.0), Value(0.128), Value(0.1)})),
              lip_push_bound(LinearInvertedPendulum{58.0, 0.817}, 0.128, 0.1), 1e-9);
  EXPECT_NE(error_of([&] { cp.set_parameter("support", Value(Eigen::VectorXd(Eigen::Vector2d(0, 1)))); })
                .find("x_min, x_max, y_min, y_max"),
            std::string::npos);
  // the CoM moves every tick (a Sine on y into a Concatenation): no allocation
  auto& wave = g.create("Sine", "wave");
  wave.set_parameter("frequency", Value(3.0));
  wave.set_parameter("amplitude", Value(0.05));
  g.create("Concatenation", "com");
  g.set_constant(g.signal("com.a"), Value(Eigen::VectorXd(Eigen::VectorXd::Constant(1, 0.02))));  // x
  g.plug("wave.out", "com.b");                                                                       // y
  g.create("Concatenation", "com3");
  g.plug("com.out", "com3.a");
  g.set_constant(g.signal("com3.b"), Value(Eigen::VectorXd(Eigen::VectorXd::Constant(1, 0.81))));
  g.plug("com3.out", "cp.com");
  g.add_sink(g.signal("cp.ddx_ref"));
  g.run(20);
  EXPECT_EQ(sotvsa::test::allocations_during([&] { for (int i = 0; i < 200; ++i) g.step(); }), 0);
}

}  // namespace
}  // namespace sotvsa::sot::test
