#include "compliance/math/compliance_misses.hpp"

#include "compliance/math/hyperstatic_residual.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <utility>

namespace sotvsa::compliance {

const char* describe(AxisVerdict verdict) {
  static const char* const text[] = {"met", "don't care (weight 0)", "too soft", "too stiff"};  // AxisVerdict's order
  const auto i = static_cast<std::size_t>(verdict);
  return i < std::size(text) ? text[i] : "?";
}

namespace {
std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}
}  // namespace

ComplianceMisses::ComplianceMisses(int na, const std::vector<TaskVech>& tasks, MissSettings settings)
    : na_(na), settings_(settings) {
  for (const auto& t : tasks) {
    Task d;
    const int m = t.m();
    for (Eigen::VectorXd* x : {&d.asked, &d.achieved, &d.error, &d.relative, &d.reach_min, &d.reach_max, &d.target})
      x->setZero(m);
    d.verdict.setZero(m);
    d.cause.setZero(m);
    d.limiting.setConstant(m, na, false);
    d.weight.resize(m);
    for (int a = 0; a < m; ++a) d.weight[a] = t.axis_weight(a);
    d.lifted.setZero(m, na);
    task_.push_back(std::move(d));
  }
  at_stiff_.setConstant(na, false);
  at_soft_.setConstant(na, false);
  Gamma_.setZero(na);
  hi_.setZero(na);
}

void ComplianceMisses::evaluate(const std::vector<Eigen::MatrixXd>& lifted, const std::vector<Eigen::MatrixXd>& achieved,
                                const std::vector<const Eigen::MatrixXd*>& reference, const Eigen::VectorXd& Gamma,
                                const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) noexcept {
  const double tol = settings_.bound_tolerance;
  for (int j = 0; j < na_; ++j) {
    at_stiff_[j] = Gamma[j] <= std::max(lo[j], kHyperstaticComplianceFloor) * (1 + tol);
    at_soft_[j] = std::isfinite(hi[j]) && Gamma[j] >= hi[j] * (1 - tol);
  }
  Gamma_ = Gamma;
  hi_ = hi;
  misses_ = 0;
  const double inf = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < task_.size(); ++k) {
    Task& d = task_[k];
    const Eigen::MatrixXd& C = lifted[k];
    d.lifted = C;
    d.limiting.setConstant(false);
    for (Eigen::Index a = 0; a < C.rows(); ++a) {
      double reach_min = 0, reach_max = 0;
      for (int j = 0; j < na_; ++j) {
        const double c2 = C(a, j) * C(a, j);
        if (c2 == 0) continue;
        reach_min += std::max(lo[j], 0.0) * c2;
        reach_max += hi[j] * c2;  // +inf with an unbounded joint
      }
      const double asked = (*reference[k])(a, a), got = achieved[k](a, a);
      d.asked[a] = asked;
      d.achieved[a] = got;
      d.error[a] = got - asked;
      d.relative[a] = asked != 0 ? (got - asked) / std::abs(asked) : (got == asked ? 0.0 : std::copysign(inf, got - asked));
      d.reach_min[a] = reach_min;
      d.reach_max[a] = reach_max;
      const double target = asked > 0 ? asked : reach_min;  // 0: stiff, as the actuators allow
      d.target[a] = target;
      AxisVerdict v = AxisVerdict::met;
      if (!(d.weight[a] > 0)) v = AxisVerdict::dont_care;
      else if (got - target > settings_.tolerance * target) v = AxisVerdict::too_soft;
      else if (target - got > settings_.tolerance * target) v = AxisVerdict::too_stiff;
      d.verdict[a] = static_cast<int>(v);
      MissCause cause = MissCause::none;
      if (v == AxisVerdict::too_soft || v == AxisVerdict::too_stiff) {
        ++misses_;
        const bool outside = target < reach_min * (1 - settings_.tolerance) || target > reach_max * (1 + settings_.tolerance);
        cause = outside ? MissCause::out_of_reach : MissCause::compromise;
        for (int j = 0; j < na_; ++j) {
          const double c2 = C(a, j) * C(a, j);
          if (v == AxisVerdict::too_soft)
            d.limiting(a, j) = at_stiff_[j] && Gamma[j] * c2 >= settings_.share_floor * got;
          else
            d.limiting(a, j) = at_soft_[j] && hi[j] * c2 >= settings_.share_floor * reach_max;
        }
      }
      d.cause[a] = static_cast<int>(cause);
    }
  }
}

std::string ComplianceMisses::describe(const std::vector<std::string>& task_names,
                                       const std::vector<std::string>& joint_names) const {
  static const char* const six[] = {"x", "y", "z", "rx", "ry", "rz"};
  std::string text;
  for (std::size_t k = 0; k < task_.size(); ++k) {
    const Task& d = task_[k];
    const int m = static_cast<int>(d.asked.size());
    for (int a = 0; a < m; ++a) {
      const AxisVerdict v = verdict(k, a);
      if (v != AxisVerdict::too_soft && v != AxisVerdict::too_stiff) continue;
      const bool soft = v == AxisVerdict::too_soft;
      std::string line = (k < task_names.size() ? task_names[k] : "task " + std::to_string(k)) + "." +
                         (m == 6 ? std::string(six[a]) : std::to_string(a)) + ": achieved " + number(d.achieved[a]) +
                         ", asked " + number(d.asked[a]);
      if (d.asked[a] > 0 && std::abs(d.relative[a]) < 10)
        line += " (" + std::string(d.error[a] > 0 ? "+" : "") + number(100 * d.relative[a]) + " %";
      else if (d.asked[a] > 0) line += " (" + number(d.achieved[a] / d.asked[a]) + " times the reference";
      else line += " (stiff: as stiff as the actuators allow is " + number(d.target[a]);
      line += std::string(", ") + compliance::describe(v) + ")";
      if (cause(k, a) == MissCause::out_of_reach) {
        line += soft ? "; out of reach: with every joint that moves it at K_max it is at least " + number(d.reach_min[a])
                     : "; out of reach: with every joint that moves it at K_min it is at most " + number(d.reach_max[a]);
      } else {
        line += "; within this axis's reach [" + number(d.reach_min[a]) + ", " + number(d.reach_max[a]) +
                "] alone: a compromise with the other axes or tasks";
      }
      // the limiting joints, largest share first
      std::vector<std::pair<double, int>> joints;
      for (int j = 0; j < na_; ++j)
        if (d.limiting(a, j)) {
          const double c2 = d.lifted(a, j) * d.lifted(a, j);
          joints.emplace_back(soft ? Gamma_[j] * c2 / d.achieved[a] : hi_[j] * c2 / d.reach_max[a], j);
        }
      std::sort(joints.begin(), joints.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
      if (joints.empty()) {
        line += soft ? "; no joint that carries it is at K_max" : "; no joint that moves it is at its soft bound";
      } else {
        line += soft ? "; at K_max, carrying it: " : "; at their soft bound (K_min, or |tau|/delta_max), moving it: ";
        for (std::size_t i = 0; i < joints.size(); ++i) {
          const int j = joints[i].second;
          if (i) line += ", ";
          line += (static_cast<std::size_t>(j) < joint_names.size() ? joint_names[static_cast<std::size_t>(j)]
                                                                     : "joint " + std::to_string(j)) +
                  " (" + number(100 * joints[i].first) + " %)";
        }
      }
      if (soft) {  // where the excess comes from when it is not the bounds: the largest free share
        int free_joint = -1;
        double free_share = 0;
        for (int j = 0; j < na_; ++j) {
          const double share = Gamma_[j] * d.lifted(a, j) * d.lifted(a, j) / d.achieved[a];
          if (!at_stiff_[j] && share > free_share) free_share = share, free_joint = j;
        }
        if (free_joint >= 0 && free_share >= 0.1)
          line += "; most of it from " +
                  (static_cast<std::size_t>(free_joint) < joint_names.size() ? joint_names[static_cast<std::size_t>(free_joint)]
                                                                              : "joint " + std::to_string(free_joint)) +
                  " (" + number(100 * free_share) + " %), not at a bound: held soft by other axes or tasks";
      }
      text += line + "\n";
    }
  }
  if (!text.empty()) text.pop_back();
  return text;
}

}  // namespace sotvsa::compliance
