// Which task axes a compliance solve missed, by how much, and why (issue 16, "misses are
// reported").
//
// What it is for: a task compliance reference is often out of reach (the jump's foot
// reference asks 2.5e-5 rad/(N m) about the rotations; the legs at K_max give 1e-3). The
// solve returns the best Gamma it can; this says, per task and axis, what was achieved,
// the error, and whether the axis could have been met at all.
//
// Per task k and axis a (the diagonal of the task's compliance, in the task's axes):
//   error        e_a = gamma_aa - gamma*_aa, relative e_a / gamma*_aa (+-inf if gamma*_aa = 0)
//   reach        [sum_j lo_j c_aj^2, sum_j hi_j c_aj^2]: the axis alone with every joint that
//                moves it at its stiff (Gamma = lo, K_max), resp. soft (K_min), bound;
//                c_j column j of the lifted Jacobian (exact on one support; on two, at the
//                C(Gamma) of the solution, which moves with Gamma)
//   target       gamma*_aa, or the stiff end of the reach if gamma*_aa = 0 (a 0 reference
//                means "stiff": as stiff as the actuators allow)
//   missed       w_aa > 0 (not "don't care") and |gamma_aa - target| > tolerance * target
// A miss is out of reach (the target is outside the reach: too soft even with every joint
// at K_max, or too stiff even at K_min) or a compromise (the axis alone could be met: other
// axes, their off-diagonal entries or other tasks hold it). The joints that limit a
// too-soft axis are those at their stiff bound that carry a share Gamma_j c_aj^2 / gamma_aa
// of at least share_floor of its compliance; those that limit a too-stiff axis, the ones
// at their soft bound that move it (hi_j c_aj^2 >= share_floor of the reach's top).
//
// The one idea: gamma_aa = sum_j Gamma_j c_aj^2 on one support and on two (C D C^T), so
// each joint's share of an axis, and the axis's reach, are read off the lifted Jacobian.
// Model/Data: sizes fixed at construction; evaluate() allocates nothing; describe()
// (text, for a diagnosis command) allocates.
#pragma once

#include "compliance/math/task_vech.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace sotvsa::compliance {

struct MissSettings {
  double tolerance = 0.1;        // relative: an axis within 10 % of its target is met
  double bound_tolerance = 1e-9; // relative: Gamma_j this close to a bound is at it
  double share_floor = 1e-3;     // a joint below this share of an axis does not limit it
};

enum class AxisVerdict { met, dont_care, too_soft, too_stiff };
enum class MissCause { none, out_of_reach, compromise };
const char* describe(AxisVerdict verdict);

class ComplianceMisses {
public:
  ComplianceMisses(int na, const std::vector<TaskVech>& tasks, MissSettings settings = {});

  // lifted[k]: the lifted Jacobian J_{k|S} or C_k(Gamma) (m_k x na); achieved[k]: gamma_k;
  // reference[k]: gamma_k* (m_k x m_k); Gamma in [lo, hi] (hi may be +inf).
  void evaluate(const std::vector<Eigen::MatrixXd>& lifted, const std::vector<Eigen::MatrixXd>& achieved,
                const std::vector<const Eigen::MatrixXd*>& reference, const Eigen::VectorXd& Gamma,
                const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) noexcept;

  const MissSettings& settings() const { return settings_; }
  int misses() const { return misses_; }  // axes missed, over every task
  // Per task k, m_k entries each (the task's axes):
  const Eigen::VectorXd& asked(std::size_t k) const { return task_[k].asked; }        // gamma*_aa
  const Eigen::VectorXd& achieved(std::size_t k) const { return task_[k].achieved; }  // gamma_aa
  const Eigen::VectorXd& error(std::size_t k) const { return task_[k].error; }        // gamma_aa - gamma*_aa
  const Eigen::VectorXd& relative_error(std::size_t k) const { return task_[k].relative; }
  const Eigen::VectorXd& reach_min(std::size_t k) const { return task_[k].reach_min; }  // every joint at K_max
  const Eigen::VectorXd& reach_max(std::size_t k) const { return task_[k].reach_max; }  // every joint at K_min
  AxisVerdict verdict(std::size_t k, int a) const { return static_cast<AxisVerdict>(task_[k].verdict[a]); }
  MissCause cause(std::size_t k, int a) const { return static_cast<MissCause>(task_[k].cause[a]); }
  // Whether joint j, at one of its bounds, limits axis a of task k (false on a met axis).
  bool limits(std::size_t k, int a, int j) const { return task_[k].limiting(a, j); }
  // At a bound after the last evaluate(): Gamma_j at lo_j (K_max), at hi_j (K_min).
  bool at_stiff_bound(int j) const { return at_stiff_[j]; }
  bool at_soft_bound(int j) const { return at_soft_[j]; }

  // One line per missed axis: "task.axis: achieved ..., asked ... (+x %, too soft); out of
  // reach: ...; limited by joints ... at K_max (share)". Axis names x y z rx ry rz for a 6-D
  // task, else their index; joint names if given (na), else 0-based indices. "" if none.
  std::string describe(const std::vector<std::string>& task_names, const std::vector<std::string>& joint_names = {}) const;

private:
  struct Task {
    Eigen::VectorXd asked, achieved, error, relative, reach_min, reach_max, target;
    Eigen::VectorXi verdict, cause;
    Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic> limiting;  // m x na
    Eigen::VectorXd weight;  // w_aa
    Eigen::MatrixXd lifted;  // a copy of c_aj, for describe()'s shares
  };
  int na_;
  MissSettings settings_;
  std::vector<Task> task_;
  Eigen::Array<bool, Eigen::Dynamic, 1> at_stiff_, at_soft_;
  Eigen::VectorXd Gamma_, hi_;
  int misses_ = 0;
};

}  // namespace sotvsa::compliance
