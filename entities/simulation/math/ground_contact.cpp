#include "simulation/math/ground_contact.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sotvsa::simulation {

void GroundContactParameters::validate() const {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("ground contact: ") + what);
  };
  require(std::isfinite(ground_height), "ground_height must be finite");
  require(std::isfinite(stiffness) && stiffness > 0, "stiffness must be > 0 [N/m]");
  require(std::isfinite(dissipation) && dissipation >= 0, "dissipation must be >= 0 [s/m]");
  require(std::isfinite(tangential_stiffness) && tangential_stiffness > 0,
          "tangential_stiffness must be > 0 [N/m]");
  require(std::isfinite(tangential_damping) && tangential_damping >= 0,
          "tangential_damping must be >= 0 [N s/m]");
  require(std::isfinite(friction) && friction >= 0, "friction must be >= 0");
}

double hunt_crossley_normal_force(const GroundContactParameters& params, double penetration,
                                  double penetration_rate) {
  if (!(penetration > 0)) return 0.0;
  const double f = params.stiffness * penetration * (1.0 + params.dissipation * penetration_rate);
  return f > 0 ? f : 0.0;  // leaving fast: the damping would pull; the ground does not
}

void set_slip(const GroundContactParameters& params, double normal_force,
              const Eigen::Vector2d& direction, ContactResponse& response) {
  response.mode = ContactMode::slip;
  response.force.head<2>() = params.friction * normal_force * direction;
  response.stiffness.head<2>().setZero();
  response.damping.head<2>().setZero();
}

void drag_anchor(const GroundContactParameters& params, const Eigen::Vector2d& p_xy, double normal_force,
                 ContactAnchor& anchor) {
  const double radius = params.friction * std::max(normal_force, 0.0) / params.tangential_stiffness;
  const Eigen::Vector2d stretch = p_xy - anchor.position;
  const double norm = stretch.norm();
  if (norm > radius) anchor.position = p_xy - stretch * (radius / norm);
  anchor.set = true;
}

ContactResponse evaluate_ground_contact(const GroundContactParameters& params,
                                        const Eigen::Vector3d& p, const Eigen::Vector3d& pdot,
                                        ContactAnchor& anchor) {
  ContactResponse r;
  const double delta = params.ground_height - p.z();
  if (!(delta > 0)) {
    anchor.set = false;  // airborne: the next touchdown starts a fresh spring
    return r;
  }
  const double delta_rate = -pdot.z();
  const double factor = 1.0 + params.dissipation * delta_rate;
  if (!(factor > 0)) {  // touching but leaving faster than 1/d: no force, no grip
    anchor.set = false;
    return r;
  }
  if (!anchor.set) {  // (re)touchdown: the tangential spring starts relaxed here
    anchor.position = p.head<2>();
    anchor.set = true;
  }
  const double fn = params.stiffness * delta * factor;
  r.force.z() = fn;
  // d f_z / d z = -k (1 + d delta'),  d f_z / d z' = -k d delta
  r.stiffness.z() = params.stiffness * factor;
  r.damping.z() = params.stiffness * params.dissipation * delta;

  const Eigen::Vector2d ft = -params.tangential_stiffness * (p.head<2>() - anchor.position) -
                             params.tangential_damping * pdot.head<2>();
  const double limit = params.friction * fn;
  const double norm = ft.norm();
  if (norm <= limit) {
    r.mode = ContactMode::stick;
    r.force.head<2>() = ft;
    r.stiffness.head<2>().setConstant(params.tangential_stiffness);
    r.damping.head<2>().setConstant(params.tangential_damping);
  } else {
    set_slip(params, fn, ft / norm, r);
  }
  return r;
}

}  // namespace sotvsa::simulation
