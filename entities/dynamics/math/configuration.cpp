#include "dynamics/math/configuration.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace sotvsa::dynamics {

namespace {
constexpr double kPi = 3.14159265358979323846;

Eigen::Quaterniond quat_of(const double* q) { return {q[6], q[3], q[4], q[5]}; }  // w x y z
void store_quat(const Eigen::Quaterniond& r, double* q) {
  q[3] = r.x();
  q[4] = r.y();
  q[5] = r.z();
  q[6] = r.w();
}
}  // namespace

// exp([v; w]) = (R, V v) with R = exp([w]x) (Rodrigues) and
// V = I + (1 - cos t)/t^2 [w]x + (t - sin t)/t^3 [w]x^2,  t = |w|  (Taylor near t = 0).
Transform exp6(const Motion& twist) {
  const Vector3& w = twist.ang;
  const double t2 = w.squaredNorm();
  const double t = std::sqrt(t2);
  double a, b, c;  // sin t / t, (1 - cos t) / t^2, (t - sin t) / t^3
  if (t < 1e-4) {
    a = 1.0 - t2 / 6.0;
    b = 0.5 - t2 / 24.0;
    c = 1.0 / 6.0 - t2 / 120.0;
  } else {
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
    c = (t - std::sin(t)) / (t2 * t);
  }
  const Matrix3 W = skew(w);
  const Matrix3 W2 = W * W;
  Transform X;
  X.R = Matrix3::Identity() + a * W + b * W2;
  X.p = (Matrix3::Identity() + b * W + c * W2) * twist.lin;
  return X;
}

// log(R, p) = (V^-1 p, w) with w = t * axis from R and
// V^-1 = I - 1/2 [w]x + (1/t^2) (1 - t sin t / (2 (1 - cos t))) [w]x^2.
Motion log6(const Transform& M) {
  const Eigen::AngleAxisd aa(M.R);
  double t = aa.angle();
  Vector3 w = aa.axis() * t;
  if (t > kPi) {  // AngleAxis may return an angle in (pi, 2 pi)
    t = 2 * kPi - t;
    w = -aa.axis() * t;
  }
  const double t2 = t * t;
  double k;
  if (t < 1e-4) k = 1.0 / 12.0 + t2 / 720.0;
  else k = (1.0 - t * std::sin(t) / (2.0 * (1.0 - std::cos(t)))) / t2;
  const Matrix3 W = skew(w);
  Motion m;
  m.ang = w;
  m.lin = (Matrix3::Identity() - 0.5 * W + k * W * W) * M.p;
  return m;
}

void integrate(const Model& model, const ConstVecRef& q, const ConstVecRef& v, VecRef q_out) {
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies[i];
    if (b.type == JointType::free_flyer) {
      const double* qi = q.data() + b.idx_q;
      const Eigen::Quaterniond r0 = quat_of(qi).normalized();
      const Transform M0{r0.toRotationMatrix(), Vector3(qi[0], qi[1], qi[2])};
      const Motion tw{v.segment<3>(b.idx_v), v.segment<3>(b.idx_v + 3)};
      const Transform dM = exp6(tw);
      const Vector3 p = M0.R * dM.p + M0.p;
      // Compose the rotation as quaternions (keeps the sign continuous along a path).
      const Eigen::Quaterniond dr(dM.R);
      Eigen::Quaterniond r = r0 * dr;
      r.normalize();
      double* qo = q_out.data() + b.idx_q;
      qo[0] = p.x();
      qo[1] = p.y();
      qo[2] = p.z();
      store_quat(r, qo);
    } else {
      q_out[b.idx_q] = q[b.idx_q] + v[b.idx_v];
    }
  }
}

void difference(const Model& model, const ConstVecRef& q0, const ConstVecRef& q1,
                VecRef v_out) {
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies[i];
    if (b.type == JointType::free_flyer) {
      const double* a = q0.data() + b.idx_q;
      const double* c = q1.data() + b.idx_q;
      const Transform M0{quat_of(a).normalized().toRotationMatrix(), Vector3(a[0], a[1], a[2])};
      const Transform M1{quat_of(c).normalized().toRotationMatrix(), Vector3(c[0], c[1], c[2])};
      const Motion tw = log6(M0.inverse_times(M1));
      v_out.segment<3>(b.idx_v) = tw.lin;
      v_out.segment<3>(b.idx_v + 3) = tw.ang;
    } else {
      v_out[b.idx_v] = q1[b.idx_q] - q0[b.idx_q];
    }
  }
}

void neutral(const Model& model, VecRef q_out) {
  q_out.setZero();
  for (int i = 1; i < model.nbodies(); ++i)
    if (model.bodies[i].type == JointType::free_flyer) q_out[model.bodies[i].idx_q + 6] = 1.0;
}

Eigen::VectorXd neutral(const Model& model) {
  Eigen::VectorXd q(model.nq);
  neutral(model, q);
  return q;
}

void random_configuration(const Model& model, std::mt19937& rng, VecRef q_out) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies[i];
    if (b.type == JointType::free_flyer) {
      for (int k = 0; k < 3; ++k) q_out[b.idx_q + k] = -1.0 + 2.0 * unit(rng);
      // A normalised 4-D Gaussian is uniform on the unit sphere: a uniform rotation.
      Eigen::Quaterniond r(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
      r.normalize();
      store_quat(r, q_out.data() + b.idx_q);
    } else {
      double lo = model.lower_position[b.idx_q], hi = model.upper_position[b.idx_q];
      const double span = b.type == JointType::revolute ? kPi : 1.0;
      if (!std::isfinite(lo)) lo = -span;
      if (!std::isfinite(hi)) hi = span;
      q_out[b.idx_q] = lo + (hi - lo) * unit(rng);
    }
  }
}

void clamp_to_limits(const Model& model, VecRef q) {
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies[i];
    if (b.type == JointType::free_flyer) {
      for (int k = 0; k < 3; ++k)
        q[b.idx_q + k] = std::clamp(q[b.idx_q + k], model.lower_position[b.idx_q + k],
                                    model.upper_position[b.idx_q + k]);
    } else {
      q[b.idx_q] = std::clamp(q[b.idx_q], model.lower_position[b.idx_q],
                              model.upper_position[b.idx_q]);
    }
  }
  normalize(model, q);
}

void normalize(const Model& model, VecRef q) {
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies[i];
    if (b.type != JointType::free_flyer) continue;
    auto quat = q.segment<4>(b.idx_q + 3);
    const double n = quat.norm();
    if (n > 0.0) quat /= n;
    else quat << 0, 0, 0, 1;
  }
}

}  // namespace sotvsa::dynamics
