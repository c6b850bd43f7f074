// The compliant contact law between one body point and a flat, horizontal ground.
//
// One idea: the ground is a field of springs and dampers that can only push. A point
// below the ground (penetration delta = h - z > 0) feels
//   normal (Hunt-Crossley, exponent 1):   f_n = max(0, k delta (1 + d delta'))
//   tangential (stick-slip anchor spring): f_t = -k_t (p_xy - a) - c_t p'_xy,
//     limited to the friction cone |f_t| <= mu f_n: beyond it the point slips, the force
//     is mu f_n along the trial direction, and the anchor a is dragged behind the point
//     so that the spring's stretch stays within the cone (drag_anchor).
// The anchor is where the point touched down (or where it last stopped sliding); it is
// the state that makes static friction hold a standing robot exactly still (a regularised
// Coulomb law f_t = -mu f_n tanh(p'/eps) creeps under any tangential load).
// Hunt-Crossley's damping grows with the penetration, so the force is continuous at
// touchdown (no jump c * v_impact as with a linear damper) and vanishes as the point
// leaves, and the clip at 0 means the ground never pulls (no adhesion).
//
// For the time stepper, the law is returned linearised at the current point state:
// the force f0 and the diagonals of K = -df/dp and C = -df/dp' (world axes; both are
// diagonal for this law, and positive: the implicit step's matrix stays definite).
#pragma once

#include <cstdint>

#include <Eigen/Core>

namespace sotvsa::simulation {

// Sized for a 58 kg humanoid standing on 8 sole corners (see README.md):
// rest penetration 58 * 9.81 / 8 / k = 0.36 mm, vertical mode sqrt(8 k / 58) = 166 rad/s
// (26 Hz), damped at rest with ratio d m g / (2 sqrt(8 k m)) = 0.89.
struct GroundContactParameters {
  double ground_height = 0.0;           // h [m]
  double stiffness = 2.0e5;             // k [N/m] per point
  double dissipation = 30.0;            // d [s/m] (Hunt-Crossley)
  double tangential_stiffness = 2.0e5;  // k_t [N/m] per point
  double tangential_damping = 2.0e3;    // c_t [N s/m] per point
  double friction = 0.8;                // mu (rubber sole on a floor)

  // Throws std::invalid_argument naming the first bad value (configuration time).
  void validate() const;
};

enum class ContactMode : std::uint8_t { separated, stick, slip };

// The state a point carries from step to step: the tangential spring's anchor.
struct ContactAnchor {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  bool set = false;
};

// The law at one point state, linearised.
struct ContactResponse {
  ContactMode mode = ContactMode::separated;
  Eigen::Vector3d force = Eigen::Vector3d::Zero();      // f0, world axes
  Eigen::Vector3d stiffness = Eigen::Vector3d::Zero();  // diag(K), K = -df/dp
  Eigen::Vector3d damping = Eigen::Vector3d::Zero();    // diag(C), C = -df/dp'
};

// The law at position p and velocity pdot (world). Sets the anchor at touchdown (the first
// state that pushes) and clears it when the point pushes no more (above the ground, or
// leaving it faster than 1/d).
ContactResponse evaluate_ground_contact(const GroundContactParameters& params,
                                        const Eigen::Vector3d& p, const Eigen::Vector3d& pdot,
                                        ContactAnchor& anchor);

// The normal force alone (no state): for tests and for the stepper's checks.
double hunt_crossley_normal_force(const GroundContactParameters& params, double penetration,
                                  double penetration_rate);

// Puts the response in slip with the tangential force mu * normal_force along the unit
// vector `direction` (x, y), and no tangential stiffness or damping.
void set_slip(const GroundContactParameters& params, double normal_force,
              const Eigen::Vector2d& direction, ContactResponse& response);

// After a slipping step to the tangential position p_xy under the normal force f_n: the
// anchor is dragged along just enough that the spring's stretch |p_xy - a| does not exceed
// mu f_n / k_t (the spring alone then holds at most the cone's force). It never moves the
// anchor further than that: setting the spring to the whole slip force when the slip came
// from the damping term would store elastic energy that no work put in (a spurious recoil).
void drag_anchor(const GroundContactParameters& params, const Eigen::Vector2d& p_xy, double normal_force,
                 ContactAnchor& anchor);

}  // namespace sotvsa::simulation
