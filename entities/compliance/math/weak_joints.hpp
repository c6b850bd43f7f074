// Joints too weak to count for a level: their columns of Cv_k set to zero (issue 16, K*
// must not flip; docs/compliance.md sec. 13).
//
// What it is for: a bounded level that is out of reach ends at a vertex: every joint with
// a nonzero column in Cv_k goes to the bound that helps, however tiny its effect, and the
// levels below keep the level's row space, so they cannot take it back. A joint whose
// effect is zero up to rounding (an axis through the task point) is then decided by the
// QP's regularisation and by rounding: on the jump's landing the first level (each sole
// soft along z, out of reach) sees the roll joints with a reach 1e-15..1e-9 of the knee's
// (levers of microns, from the posture's sway), and their K* flipped 115 <-> 1843 N m/rad
// between 5 ms solves, while the pitch joints (reach >= 1e-7) held their K*.
//
// The one idea: a joint whose reach on level k, ||Cv_k e_j|| (hi_j - lo_j) (how much its
// whole range can change the level's fit), is below `threshold` times the largest reach
// on that level does not take part in it: its column is zeroed before the hierarchy's
// analysis, so the level neither moves it nor fixes it for the levels below. The level
// loses at most threshold x its strongest reach per joint dropped. This is a tolerance
// for "zero effect", not a smoothing: a joint whose effect passes through zero (its lever
// crossing the task point) still switches where its reach crosses the threshold, as in the
// strict hierarchy it switches at zero (the limits in docs/compliance.md sec. 13).
// Model/Data: nothing stored; allocates nothing.
#pragma once

#include <Eigen/Core>

namespace sotvsa::compliance {

// Zeroes in Cv (rows x na) the nonzero columns whose reach ||Cv e_j|| (hi_j - lo_j) is below
// threshold x the largest one (threshold in [0, 1); 0: none). A joint with an infinite range
// (an unbounded solve) is measured by its column alone. Returns how many it zeroed.
int drop_weak_joints(Eigen::MatrixXd& Cv, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                     double threshold) noexcept;

}  // namespace sotvsa::compliance
