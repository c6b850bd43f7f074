// A saved warm start of a hierarchical QP workspace (hierarchical_qp.hpp): what the next
// solve starts from (x, each level's working set at its end and its rows' own states),
// without the factorisations and results.
//
// The one idea: two problems that alternate on one workspace each keep their own warm
// start. ConstrainedInverseDynamics solves the exact optimum and, in a transition, the
// rate-bounded one after it in the same tick (docs/hqp.md sec. 6.17): from one workspace
// each would start from the other's active set, which differs exactly in the rows that
// make the transition (the rate rows, the bound that moved the optimum), and rebuild them
// one active-set step each. Saved and restored around the other's solve, each starts from
// its own last solve, as if it ran alone. A few vectors of the rows' size: the copy
// allocates nothing (the sizes are fixed when made).
#pragma once

#include "sot/math/hierarchical_qp.hpp"

#include <cstdint>
#include <vector>

namespace sotvsa::sot {

class HqpWarmStart {
public:
  explicit HqpWarmStart(const HqpWorkspace& ws);

  // Saves the warm start ws would give its next solve (nothing to save after a reset():
  // valid() is false then).
  void save(const HqpWorkspace& ws);
  // Puts the saved warm start into ws (false, ws untouched: nothing valid saved, or ws made
  // for other sizes).
  bool restore(HqpWorkspace& ws) const;
  bool valid() const { return valid_; }
  void clear() { valid_ = false; }

private:
  bool valid_ = false;
  Eigen::VectorXd x_;
  std::vector<std::uint64_t> mask_;
  std::vector<HqpRowState> side_, own_;
};

}  // namespace sotvsa::sot
