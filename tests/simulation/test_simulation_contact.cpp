// The ground contact law at one point (ground_contact.hpp), against its formulas and
// finite differences.
#include <gtest/gtest.h>

#include "simulation/math/ground_contact.hpp"

namespace sotvsa::simulation {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

TEST(GroundContact, NoForceAboveTheGroundAndTheAnchorIsCleared) {
  GroundContactParameters p;
  ContactAnchor anchor{Vector2d(1, 2), true};
  const ContactResponse r = evaluate_ground_contact(p, Vector3d(0, 0, 1e-6), Vector3d(0, 0, -1), anchor);
  EXPECT_EQ(r.mode, ContactMode::separated);
  EXPECT_EQ(r.force, Vector3d::Zero());
  EXPECT_FALSE(anchor.set);
}

TEST(GroundContact, TheNormalForceIsHuntCrossleyAndNeverPulls) {
  GroundContactParameters p;
  for (double delta = 0; delta <= 5e-3; delta += 2.5e-4)
    for (double rate = -2; rate <= 2; rate += 0.05) {
      ContactAnchor anchor;
      const ContactResponse r =
          evaluate_ground_contact(p, Vector3d(0.3, -0.1, -delta), Vector3d(0, 0, -rate), anchor);
      const double expected = std::max(0.0, p.stiffness * delta * (1 + p.dissipation * rate));
      EXPECT_NEAR(r.force.z(), expected, 1e-9 * (1 + expected)) << delta << " " << rate;
      EXPECT_GE(r.force.z(), 0.0);
      EXPECT_EQ(r.force.z(), hunt_crossley_normal_force(p, delta, rate));
    }
}

TEST(GroundContact, TheForceIsContinuousAtTouchdown) {
  // A linear damper would jump to c * v at first contact; Hunt-Crossley starts at zero.
  GroundContactParameters p;
  ContactAnchor anchor;
  const ContactResponse r = evaluate_ground_contact(p, Vector3d(0, 0, -1e-9), Vector3d(0, 0, -2.0), anchor);
  EXPECT_LT(r.force.z(), p.stiffness * 1e-9 * (1 + 2 * p.dissipation) * 1.0000001);
  EXPECT_LT(r.force.z(), 0.02);  // N, for a 2 m/s impact
}

TEST(GroundContact, TheAnchorIsWhereThePointTouchedDown) {
  GroundContactParameters p;
  ContactAnchor anchor;
  evaluate_ground_contact(p, Vector3d(0.25, -0.5, -1e-4), Vector3d(1, 0, -0.1), anchor);
  ASSERT_TRUE(anchor.set);
  EXPECT_EQ(anchor.position, Vector2d(0.25, -0.5));
}

TEST(GroundContact, TheLinearisationIsTheDerivativeOfTheLaw) {
  // K = -df/dp and C = -df/dp' against central differences, in stick (fixed anchor).
  GroundContactParameters p;
  const ContactAnchor anchor{Vector2d(0.1, 0.2), true};
  const Vector3d x(0.1 + 2e-5, 0.2 - 1e-5, -4e-4), xd(0.01, -0.02, -0.05);
  ContactAnchor a0 = anchor;
  const ContactResponse r = evaluate_ground_contact(p, x, xd, a0);
  ASSERT_EQ(r.mode, ContactMode::stick);
  for (int i = 0; i < 3; ++i) {
    const double e = i < 2 ? 1e-8 : 1e-9;
    Vector3d dx = Vector3d::Zero();
    dx[i] = e;
    ContactAnchor a1 = anchor, a2 = anchor, a3 = anchor, a4 = anchor;
    const Vector3d dfdx = (evaluate_ground_contact(p, x + dx, xd, a1).force -
                           evaluate_ground_contact(p, x - dx, xd, a2).force) / (2 * e);
    const Vector3d dfdv = (evaluate_ground_contact(p, x, xd + dx / e * 1e-6, a3).force -
                           evaluate_ground_contact(p, x, xd - dx / e * 1e-6, a4).force) / 2e-6;
    for (int j = 0; j < 3; ++j) {
      const double k_expected = i == j ? r.stiffness[i] : 0.0;
      const double c_expected = i == j ? r.damping[i] : 0.0;
      EXPECT_NEAR(-dfdx[j], k_expected, 1e-5 * r.stiffness.maxCoeff()) << i << j;
      EXPECT_NEAR(-dfdv[j], c_expected, 1e-5 * r.damping.maxCoeff()) << i << j;
    }
  }
}

TEST(GroundContact, BeyondTheConeThePointSlipsWithMuTimesTheNormalForce) {
  GroundContactParameters p;
  ContactAnchor anchor{Vector2d(0, 0), true};
  const Vector3d x(0.01, 0.0, -5e-4);  // 1 cm from the anchor: k_t * 0.01 = 2000 N >> mu f_n
  ContactResponse r = evaluate_ground_contact(p, x, Vector3d::Zero(), anchor);
  ASSERT_EQ(r.mode, ContactMode::slip);
  const double fn = p.stiffness * 5e-4;
  EXPECT_NEAR(r.force.z(), fn, 1e-9);
  EXPECT_NEAR(r.force.head<2>().norm(), p.friction * fn, 1e-9);
  EXPECT_LT(r.force.x(), 0.0) << "friction pulls the point back toward its anchor";
  EXPECT_EQ(r.stiffness.head<2>(), Vector2d::Zero());
  // The anchor is dragged to the cone's radius: the spring alone gives the slip force.
  drag_anchor(p, x.head<2>(), r.force.z(), anchor);
  const Vector2d spring = -p.tangential_stiffness * (x.head<2>() - anchor.position);
  EXPECT_NEAR((spring - r.force.head<2>()).norm(), 0.0, 1e-9);
  // ... and the next evaluation at rest there is at the edge of the cone: it sticks.
  r = evaluate_ground_contact(p, x, Vector3d::Zero(), anchor);
  EXPECT_EQ(r.mode, ContactMode::stick);
}

TEST(GroundContact, DraggingTheAnchorNeverStretchesTheSpring) {
  // A slip caused by the damping term (a fast point, a relaxed spring) leaves the anchor
  // where it is: the stretch, and the energy stored in it, only come from motion.
  GroundContactParameters p;
  ContactAnchor anchor{Vector2d(0, 0), true};
  const double fn = 100;  // radius mu f_n / k_t = 0.4 mm
  drag_anchor(p, Vector2d(1e-4, 0), fn, anchor);
  EXPECT_EQ(anchor.position, Vector2d(0, 0));
  drag_anchor(p, Vector2d(1e-3, 0), fn, anchor);
  EXPECT_NEAR(anchor.position.x(), 1e-3 - p.friction * fn / p.tangential_stiffness, 1e-15);
  EXPECT_EQ(anchor.position.y(), 0.0);
}

TEST(GroundContact, BadParametersAreRefused) {
  GroundContactParameters p;
  p.stiffness = 0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = GroundContactParameters{};
  p.friction = -0.1;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = GroundContactParameters{};
  p.dissipation = std::nan("");
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace sotvsa::simulation
