#include "sot/math/hqp_warm_start.hpp"

#include <algorithm>

namespace sotvsa::sot {

HqpWarmStart::HqpWarmStart(const HqpWorkspace& ws)
    : x_(ws.x), mask_(ws.prev_mask_), side_(ws.prev_side_), own_(ws.prev_own_) {}

void HqpWarmStart::save(const HqpWorkspace& ws) {
  valid_ = ws.have_previous_ && ws.x.size() == x_.size() && ws.prev_mask_.size() == mask_.size();
  if (!valid_) return;
  x_ = ws.x;  // same sizes: no allocation
  std::copy(ws.prev_mask_.begin(), ws.prev_mask_.end(), mask_.begin());
  std::copy(ws.prev_side_.begin(), ws.prev_side_.end(), side_.begin());
  std::copy(ws.prev_own_.begin(), ws.prev_own_.end(), own_.begin());
}

bool HqpWarmStart::restore(HqpWorkspace& ws) const {
  if (!valid_ || ws.x.size() != x_.size() || ws.prev_mask_.size() != mask_.size()) return false;
  ws.x = x_;
  std::copy(mask_.begin(), mask_.end(), ws.prev_mask_.begin());
  std::copy(side_.begin(), side_.end(), ws.prev_side_.begin());
  std::copy(own_.begin(), own_.end(), ws.prev_own_.begin());
  ws.have_previous_ = true;
  return true;
}

}  // namespace sotvsa::sot
