// Configuration-space tools: q lives on a manifold when the model has a free flyer
// (position + unit quaternion, nq = nv + 1), so q + v dt is replaced by an exponential map.
//
// One idea: a velocity v (size nv) applied for a unit time moves the free flyer along the
// constant body twist v (the SE(3) exponential, exact for a constant twist), and every
// other joint by v_k. difference is its inverse (the SE(3) logarithm), so that
//   integrate(q0, difference(q0, q1)) = q1.
// The free flyer's twist is in the body frame (see model.hpp): oM(q (+) v) = oM(q) exp(v).
#pragma once

#include <random>

#include <Eigen/Core>

#include "dynamics/math/model.hpp"
#include "dynamics/math/spatial.hpp"

namespace sotvsa::dynamics {

using ConstVecRef = Eigen::Ref<const Eigen::VectorXd>;
using VecRef = Eigen::Ref<Eigen::VectorXd>;

// SE(3) exponential of a body twist (v, w) and its logarithm (rotation angle in [0, pi]).
Transform exp6(const Motion& twist);
Motion log6(const Transform& M);

// q_out = q (+) v (v already multiplied by dt). q_out may alias q.
void integrate(const Model& model, const ConstVecRef& q, const ConstVecRef& v, VecRef q_out);
// v_out = q1 (-) q0: the velocity that takes q0 to q1 in unit time.
void difference(const Model& model, const ConstVecRef& q0, const ConstVecRef& q1,
                VecRef v_out);
// Zero joint angles, free flyer at the origin with the identity rotation.
void neutral(const Model& model, VecRef q_out);
Eigen::VectorXd neutral(const Model& model);  // allocates: configuration time
// Uniform within the position limits; where a joint is unlimited, within [-pi, pi] (or
// [-1, 1] m); the free flyer's position in [-1, 1]^3 and a uniformly random rotation.
void random_configuration(const Model& model, std::mt19937& rng, VecRef q_out);
// Joint positions clamped to their limits; the free flyer's quaternion normalised.
void clamp_to_limits(const Model& model, VecRef q);
// Renormalises the free flyer's quaternion (after an integrator that adds to q).
void normalize(const Model& model, VecRef q);

}  // namespace sotvsa::dynamics
