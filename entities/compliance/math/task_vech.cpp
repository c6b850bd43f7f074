#include "compliance/math/task_vech.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace sotvsa::compliance {

TaskVech::TaskVech(int m) : TaskVech(m, Eigen::VectorXd::Ones(m > 0 ? m : 0), Eigen::MatrixXd::Ones(m > 0 ? m : 0, m > 0 ? m : 0)) {}

TaskVech::TaskVech(int m, const Eigen::VectorXd& scale, const Eigen::MatrixXd& weight) : m_(m), scale_(scale) {
  if (m < 1) throw std::invalid_argument("task size must be >= 1, got " + std::to_string(m));
  if (scale.size() != m)
    throw std::invalid_argument("task scaling has " + std::to_string(scale.size()) + " entries, the task " +
                                std::to_string(m));
  if (weight.rows() != m || weight.cols() != m)
    throw std::invalid_argument("task weights are " + std::to_string(weight.rows()) + "x" +
                                std::to_string(weight.cols()) + ", the task needs " + std::to_string(m) + "x" +
                                std::to_string(m));
  for (int a = 0; a < m; ++a)
    if (!(scale[a] > 0) || !std::isfinite(scale[a]))
      throw std::invalid_argument("task scaling entries must be finite and > 0 (entry " + std::to_string(a) + ")");
  axis_weight_ = weight.diagonal();
  for (int b = 0; b < m; ++b)
    for (int a = 0; a <= b; ++a) {
      const double w = weight(a, b);
      if (!(w >= 0) || !std::isfinite(w) || w != weight(b, a))
        throw std::invalid_argument("task weights must be finite, >= 0 and symmetric (entry " + std::to_string(a) +
                                    "," + std::to_string(b) + ")");
      row_a_.push_back(a);
      row_b_.push_back(b);
      row_weight_.push_back(std::sqrt(w) * (a == b ? 1.0 : std::sqrt(2.0)) * scale[a] * scale[b]);
    }
}

void TaskVech::build_rows(const Eigen::Ref<const Eigen::MatrixXd>& J, Eigen::Ref<Eigen::MatrixXd> cv) const noexcept {
  for (Eigen::Index j = 0; j < J.cols(); ++j)
    for (std::size_t r = 0; r < row_a_.size(); ++r)
      cv(static_cast<Eigen::Index>(r), j) = row_weight_[r] * J(row_a_[r], j) * J(row_b_[r], j);
}

void TaskVech::build_target(const Eigen::MatrixXd& g, Eigen::VectorXd& v) const noexcept {
  for (std::size_t r = 0; r < row_a_.size(); ++r) {
    const int a = row_a_[r], b = row_b_[r];
    v[static_cast<Eigen::Index>(r)] = row_weight_[r] * 0.5 * (g(a, b) + g(b, a));
  }
}

void TaskVech::dual_matrix(const Eigen::Ref<const Eigen::VectorXd>& r, Eigen::MatrixXd& R) const noexcept {
  R.setZero();
  for (std::size_t k = 0; k < row_a_.size(); ++k) {
    const int a = row_a_[k], b = row_b_[k];
    const double x = row_weight_[k] * r[static_cast<Eigen::Index>(k)];
    if (a == b) {
      R(a, a) += x;
    } else {
      R(a, b) += 0.5 * x;
      R(b, a) += 0.5 * x;
    }
  }
}

int task_size_of_vech(Eigen::Index n) {
  for (int m = 1; m * (m + 1) / 2 <= n; ++m)
    if (m * (m + 1) / 2 == n) return m;
  return -1;
}

Eigen::VectorXd vech(const Eigen::MatrixXd& s) {
  const Eigen::Index m = s.rows();
  Eigen::VectorXd v(m * (m + 1) / 2);
  Eigen::Index r = 0;
  for (Eigen::Index b = 0; b < m; ++b)
    for (Eigen::Index a = 0; a <= b; ++a) v[r++] = 0.5 * (s(a, b) + s(b, a));
  return v;
}

Eigen::MatrixXd unvech(const Eigen::VectorXd& v, int m) {
  if (m < 1 || v.size() != m * (m + 1) / 2)
    throw std::invalid_argument("a vech of a " + std::to_string(m) + "x" + std::to_string(m) + " matrix has " +
                                std::to_string(m * (m + 1) / 2) + " entries, got " + std::to_string(v.size()));
  Eigen::MatrixXd s(m, m);
  Eigen::Index r = 0;
  for (int b = 0; b < m; ++b)
    for (int a = 0; a <= b; ++a) s(a, b) = s(b, a) = v[r++];
  return s;
}

Eigen::VectorXd six_d_scaling(double length) {
  Eigen::VectorXd t(6);
  t << 1, 1, 1, length, length, length;
  return t;
}

}  // namespace sotvsa::compliance
