// Spatial algebra for rigid-body dynamics (Featherstone, "Rigid Body Dynamics Algorithms",
// 2008, ch. 2), written for speed: every quantity is a pair of fixed-size 3-vectors or a
// (rotation, translation) pair, and transforms act on them directly. No 6x6 matrix is
// ever built for a transform.
//
// Conventions used throughout the library (the same as Pinocchio's):
//  - A Motion (twist, spatial velocity or acceleration) is (linear, angular) = (v, w),
//    the linear part being the velocity of the body point at the frame origin.
//  - A Force (wrench, momentum) is (linear, angular) = (f, n), n the moment about the
//    frame origin.
//  - A Transform aMb = (R, p) maps coordinates in frame b to frame a: x_a = R x_b + p.
//    R's columns are b's axes seen in a, p is b's origin seen in a.
//    act(m) expresses in a a motion given in b; act_inv does the converse.
//  - Inertia = (mass m, first moment h = m c, rotational inertia I about the frame
//    origin), all in the frame's coordinates. This form adds linearly (a composite body is
//    the sum of its parts' inertias expressed in one frame) and moves between frames
//    without division.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sotvsa::dynamics {

using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

// [a]x : the matrix of the cross product a x (.).
inline Matrix3 skew(const Vector3& a) {
  Matrix3 s;
  s << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return s;
}

// What a motion and a force share: a pair of 3-vectors (linear, angular) and the vector
// space operations on them. Derived (Motion or Force, below) adds what is its own; the
// operations return Derived, so a motion never adds to a force.
template <class Derived>
struct SpatialPair {
  Vector3 lin = Vector3::Zero();
  Vector3 ang = Vector3::Zero();

  SpatialPair() = default;
  SpatialPair(const Vector3& linear, const Vector3& angular) : lin(linear), ang(angular) {}

  static Derived zero() { return Derived(); }
  Vector6 vector() const {
    Vector6 v;
    v.head<3>() = lin;
    v.tail<3>() = ang;
    return v;
  }
  static Derived from(const Vector6& v) { return {v.head<3>(), v.tail<3>()}; }

  Derived operator+(const Derived& o) const { return {lin + o.lin, ang + o.ang}; }
  Derived operator-(const Derived& o) const { return {lin - o.lin, ang - o.ang}; }
  Derived& operator+=(const Derived& o) {
    lin += o.lin;
    ang += o.ang;
    return static_cast<Derived&>(*this);
  }
  Derived& operator-=(const Derived& o) {
    lin -= o.lin;
    ang -= o.ang;
    return static_cast<Derived&>(*this);
  }
};

// A spatial motion vector (twist, spatial velocity or acceleration).
struct Motion : SpatialPair<Motion> {
  using SpatialPair::SpatialPair;

  Motion operator*(double s) const { return {lin * s, ang * s}; }
  // Motion cross motion: (this) x m, the derivative of m carried by a frame moving with
  // velocity (this).
  Motion cross(const Motion& m) const {
    return {ang.cross(m.lin) + lin.cross(m.ang), ang.cross(m.ang)};
  }
};

// A spatial force vector (wrench or momentum).
struct Force : SpatialPair<Force> {
  using SpatialPair::SpatialPair;

  // Power: the dual pairing <f, m>.
  double dot(const Motion& m) const { return lin.dot(m.lin) + ang.dot(m.ang); }
};

// Motion cross force: v x* f, the derivative of f carried by a frame moving with v.
inline Force cross_force(const Motion& v, const Force& f) {
  return {v.ang.cross(f.lin), v.ang.cross(f.ang) + v.lin.cross(f.lin)};
}

// A rigid transform aMb = (R, p); see the conventions above.
struct Transform {
  Matrix3 R = Matrix3::Identity();
  Vector3 p = Vector3::Zero();

  static Transform identity() { return {}; }
  Transform operator*(const Transform& b) const { return {R * b.R, R * b.p + p}; }
  Transform inverse() const { return {R.transpose(), -(R.transpose() * p)}; }
  // inverse() * b without forming the inverse.
  Transform inverse_times(const Transform& b) const {
    return {R.transpose() * b.R, R.transpose() * (b.p - p)};
  }
  Vector3 act_point(const Vector3& x) const { return R * x + p; }
  Vector3 act_inv_point(const Vector3& x) const { return R.transpose() * (x - p); }

  Motion act(const Motion& m) const {
    const Vector3 w = R * m.ang;
    return {R * m.lin + p.cross(w), w};
  }
  Motion act_inv(const Motion& m) const {
    return {R.transpose() * (m.lin - p.cross(m.ang)), R.transpose() * m.ang};
  }
  Force act(const Force& f) const {
    const Vector3 fl = R * f.lin;
    return {fl, R * f.ang + p.cross(fl)};
  }
  Force act_inv(const Force& f) const {
    return {R.transpose() * f.lin, R.transpose() * (f.ang - p.cross(f.lin))};
  }
  Eigen::Matrix4d homogeneous() const {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = R;
    T.topRightCorner<3, 1>() = p;
    return T;
  }
  // The 6x6 matrix of act() on motions; for tests and callers that need it, never used
  // inside the algorithms.
  Matrix6 action_matrix() const {
    Matrix6 X = Matrix6::Zero();
    X.topLeftCorner<3, 3>() = R;
    X.topRightCorner<3, 3>() = skew(p) * R;
    X.bottomRightCorner<3, 3>() = R;
    return X;
  }
};

// Rotation about the z axis by angle q, given its cosine and sine.
inline Matrix3 rot_z(double c, double s) {
  Matrix3 r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

// Spatial inertia of a rigid body (or of a composite of bodies) in some frame.
struct Inertia {
  double m = 0.0;
  Vector3 h = Vector3::Zero();   // m * c, c the centre of mass
  Matrix3 I = Matrix3::Zero();   // rotational inertia about the frame origin

  static Inertia zero() { return {}; }
  // From mass, centre of mass c and rotational inertia about the centre of mass Ic.
  static Inertia from_com(double mass, const Vector3& c, const Matrix3& Ic) {
    const Matrix3 sc = skew(c);
    return {mass, mass * c, Ic - mass * sc * sc};
  }
  Vector3 com() const { return m > 0.0 ? Vector3(h / m) : Vector3::Zero(); }
  Matrix3 inertia_about_com() const {
    if (m <= 0.0) return I;
    const Matrix3 sc = skew(h / m);
    return I + m * sc * sc;
  }

  Inertia& operator+=(const Inertia& o) {
    m += o.m;
    h += o.h;
    I += o.I;
    return *this;
  }
  Inertia operator+(const Inertia& o) const {
    Inertia r = *this;
    r += o;
    return r;
  }

  // Momentum of the body moving with twist v: f = m v - h x w, n = I w + h x v.
  Force operator*(const Motion& v) const {
    return {m * v.lin - h.cross(v.ang), I * v.ang + h.cross(v.lin)};
  }
  // Kinetic energy 1/2 v' I v.
  double kinetic_energy(const Motion& v) const { return 0.5 * ((*this) * v).dot(v); }

  // This inertia (given in frame b) expressed in frame a, for aMb = X = (R, p).
  // Derivation: I_c is rotated, then moved from the centre of mass to a's origin:
  //   I_a = R I_b R' + m([Rc]x^2 - [Rc + p]x^2)  with m c = h; the bracket expands to
  //   -([Rh]x[p]x + [p]x[Rh]x + m [p]x^2), which needs no division by m, and with
  //   [a]x[b]x = b a' - (a.b) Id it is  -(p Rh' + Rh p' + m p p' - (2 Rh.p + m p.p) Id).
  Inertia transformed(const Transform& X) const {
    const Vector3 Rh = X.R * h;
    const Vector3& p = X.p;
    Inertia r;
    r.m = m;
    r.h = Rh + m * p;
    const Matrix3 RI = X.R * I;
    const Vector3 w = Rh + 0.5 * m * p;  // p Rh' + Rh p' + m p p' = p w' + w p'
    const double d = 2.0 * Rh.dot(p) + m * p.squaredNorm();
    // Symmetric: compute the six distinct entries of R I R' - (p w' + w p') + d Id.
    for (int a = 0; a < 3; ++a)
      for (int b = a; b < 3; ++b) {
        const double v = RI.row(a).dot(X.R.row(b)) - (p[a] * w[b] + w[a] * p[b]);
        r.I(a, b) = r.I(b, a) = a == b ? v + d : v;
      }
    return r;
  }

  // The same for a proper rotation X.R (R'R = Id, det R = 1, as every placement the
  // algorithms compose is, to rounding), with fewer products: 28 multiplications for R I R'
  // instead of 45, for the per-body world inertias of crba and the centroidal matrix.
  // Equal to transformed() to a few ulps of |I|. Derivation: with s = I_zz,
  //   I = s Id + L E' + [v]x,  L = [[Ixx - s, Ixy], [Ixy, Iyy - s], [2 Ixz, 2 Iyz]],
  //   E = the first two columns of Id, v = (-Iyz, Ixz, 0), so
  //   R I R' = s Id + (R L)(R E)' + [R v]x:
  // rows 1 and 2 of R L give five entries of (R L)(R E)', the antisymmetric [R v]x comes
  // in through the off-diagonal entries only, and the trace (invariant) gives entry (0, 0).
  Inertia transformed_proper(const Transform& X) const {
    Inertia r;
    transform_proper_into(X, r);
    return r;
  }
  // transformed_proper(X) written into r (not *this), in place: the algorithms' per-body
  // loops call this one, inlined, because a returned Inertia is stored on the stack in
  // halves and read back whole by the copy into its destination, which stalls each load
  // on a failed store forward (16 % of CRBA's first pass).
  [[gnu::always_inline]] inline void transform_proper_into(const Transform& X, Inertia& r) const {
    const Matrix3& R = X.R;
    const Vector3& p = X.p;
    const Vector3 Rh = R * h;
    r.m = m;
    r.h = Rh + m * p;
    const Vector3 w = Rh + 0.5 * m * p;  // as in transformed()
    const double d = 2.0 * Rh.dot(p) + m * p.squaredNorm();
    const double s = I(2, 2), a = I(0, 0) - s, e = I(1, 1) - s, b = I(0, 1);
    const double c2 = 2.0 * I(0, 2), f2 = 2.0 * I(1, 2);
    // Rows 1 and 2 of R L.
    const double l10 = R(1, 0) * a + R(1, 1) * b + R(1, 2) * c2;
    const double l11 = R(1, 0) * b + R(1, 1) * e + R(1, 2) * f2;
    const double l20 = R(2, 0) * a + R(2, 1) * b + R(2, 2) * c2;
    const double l21 = R(2, 0) * b + R(2, 1) * e + R(2, 2) * f2;
    const double t11 = l10 * R(1, 0) + l11 * R(1, 1);
    const double t22 = l20 * R(2, 0) + l21 * R(2, 1);
    const Vector3 u = I(0, 2) * R.col(1) - I(1, 2) * R.col(0);  // R v
    const double t10 = l10 * R(0, 0) + l11 * R(0, 1) + u[2];
    const double t20 = l20 * R(0, 0) + l21 * R(0, 1) - u[1];
    const double t21 = l20 * R(1, 0) + l21 * R(1, 1) + u[0];
    const double t00 = (a + e) - t11 - t22;
    const double sd = s + d;
    r.I(0, 0) = t00 + sd - 2.0 * p[0] * w[0];
    r.I(1, 1) = t11 + sd - 2.0 * p[1] * w[1];
    r.I(2, 2) = t22 + sd - 2.0 * p[2] * w[2];
    r.I(1, 0) = r.I(0, 1) = t10 - (p[1] * w[0] + w[1] * p[0]);
    r.I(2, 0) = r.I(0, 2) = t20 - (p[2] * w[0] + w[2] * p[0]);
    r.I(2, 1) = r.I(1, 2) = t21 - (p[2] * w[1] + w[2] * p[1]);
  }

  // The 6x6 matrix mapping a motion (lin, ang) to the momentum (lin, ang).
  Matrix6 matrix() const {
    Matrix6 M;
    const Matrix3 sh = skew(h);
    M.topLeftCorner<3, 3>() = m * Matrix3::Identity();
    M.topRightCorner<3, 3>() = -sh;
    M.bottomLeftCorner<3, 3>() = sh;
    M.bottomRightCorner<3, 3>() = I;
    return M;
  }
};

// A 6x6 spatial inertia (articulated-body inertia) expressed in a child frame, moved to
// the parent frame: Ia_parent = X^-T Ia_child X^-1 for X = parentMchild. Done blockwise
// (rotate the four 3x3 blocks, then shift by p with cross products), about a third of
// the cost of two dense 6x6 products.
inline Matrix6 inertia6_to_parent(const Transform& X, const Matrix6& Ia) {
  const Matrix3& R = X.R;
  const Matrix3 A = R * Ia.topLeftCorner<3, 3>() * R.transpose();
  const Matrix3 B = R * Ia.topRightCorner<3, 3>() * R.transpose();
  const Matrix3 C = R * Ia.bottomRightCorner<3, 3>() * R.transpose();
  const Matrix3 P = skew(X.p);
  // With motions (v, w) at the parent origin, the child-origin motion is (v - P w, w);
  // forces come back with n += P f. Hence
  //   [A, B - A P; P A + B', C - B' P + P (B - A P)].
  const Matrix3 B2 = B - A * P;
  Matrix6 out;
  out.topLeftCorner<3, 3>() = A;
  out.topRightCorner<3, 3>() = B2;
  out.bottomLeftCorner<3, 3>() = B2.transpose();
  out.bottomRightCorner<3, 3>() = C - B.transpose() * P + P * B2;
  return out;
}

}  // namespace sotvsa::dynamics
