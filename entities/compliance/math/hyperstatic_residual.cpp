#include "compliance/math/hyperstatic_residual.hpp"

namespace sotvsa::compliance {

HyperstaticResidual::HyperstaticResidual(int na, const std::vector<TaskVech>& tasks) : tasks_(tasks) {
  int rows = 0, task_rows = 0;
  for (const auto& t : tasks_) {
    task_row_.push_back(task_rows);
    row_.push_back(rows);
    task_rows += t.m();
    rows += t.rows();
  }
  Jr_.setZero(rows, na);
  P_.setZero(task_rows, na);  // nz < na on a hyperstatic support
  X_.setZero(task_rows, na);
  Call_.setZero(task_rows, na);
  r_.setZero(rows);
}

void HyperstaticResidual::prepare(const SupportLifting& lifting, const std::vector<const Eigen::MatrixXd*>& J) noexcept {
  nz_ = lifting.nz();
  Eigen::Index row = 0;
  for (std::size_t k = 0; k < tasks_.size(); ++k) {
    const Eigen::Index m = tasks_[k].m();
    P_.block(row, 0, m, nz_).noalias() = *J[k] * lifting.Z();
    row += m;
  }
}

double HyperstaticResidual::evaluate(SupportLifting& lifting, const std::vector<Eigen::VectorXd>& v,
                                     const Eigen::VectorXd& Gamma) noexcept {
  lifting.factor_hyperstatic(Gamma);
  auto X = X_.leftCols(nz_);
  X = P_.leftCols(nz_);
  lifting.lift_reduced(X, Call_);  // C(Gamma) of every task, stacked
  for (std::size_t k = 0; k < tasks_.size(); ++k) {
    const Eigen::Index n = tasks_[k].rows();
    auto Cv = Jr_.middleRows(row_[k], n);
    tasks_[k].build_rows(Call_.middleRows(task_row_[k], tasks_[k].m()), Cv);
    r_.segment(row_[k], n).noalias() = Cv * Gamma;
    r_.segment(row_[k], n) -= v[k];
  }
  return 0.5 * r_.squaredNorm();
}

}  // namespace sotvsa::compliance
