-- The capture-point CoM law on the whole-body stage of hrp2.balance_controller: a
-- CapturePointCom (entities/sot, docs/hqp.md sec. 6.9) takes the CoM task's reference
-- acceleration from the capture point, with the CoP it asks for kept inside the two
-- soles' box less a margin; the height keeps the CoM feature's PD gains.
--
--   local capture = dofile("scripts/wholebody/capture_point.lua")
--   local cp = capture.com_law(c, {gain = 10, margin = 0.02})  -- c: hrp2.balance_controller's
--   capture.support_box(model, geometry[, frames]) -> {x_min, x_max, y_min, y_max} of both soles
--   (or of the soles named in frames, e.g. {"r_sole"}) [m]
--   capture.cop_reach(centres, cone, weight) -> the box of the CoP the constrained stage's
--   cones let the soles give (docs/hqp.md sec. 6.19)
-- On the constrained stage the law's box is also kept reach_margin (2 mm) inside that reach:
-- a CoP asked on the reach's edge leaves the levels below the CoM infeasible by rounding,
-- and their least-squares answer moves the soles' internal forces by tens of newtons.
-- Call it before the rate groups are made (hrp2.rate_groups, with cp in c.wholebody): the
-- law then runs in the whole-body group.
local capture = {}

-- HRP-2's sole rectangle in its frame (scripts/models/hrp2_vsa.urdf; SotTorqueSolver's
-- defaults): length, width, centre x.
capture.sole = {length = 0.23, width = 0.136, center_x = 0.015}

-- The box around both soles' rectangles, world x, y, from the model's placements now
-- (the soles flat on the ground and side by side, as they stand in balance.lua: the box
-- is then their convex hull).
function capture.support_box(model, sole, frames)
  sole = sole or capture.sole
  local box = {math.huge, -math.huge, math.huge, -math.huge}
  for _, f in ipairs(frames or {"r_sole", "l_sole"}) do
    local P = model[f .. "_placement"](now())
    for _, sx in ipairs{-1, 1} do
      for _, sy in ipairs{-1, 1} do
        local lx, ly = sole.center_x + sx * sole.length / 2, sy * sole.width / 2
        local x = P[1][4] + P[1][1] * lx + P[1][2] * ly
        local y = P[2][4] + P[2][1] * lx + P[2][2] * ly
        box = {math.min(box[1], x), math.max(box[2], x), math.min(box[3], y), math.max(box[4], y)}
      end
    end
  end
  return box
end

-- The ground height under the soles (their frames' mean z).
local function ground_height(model)
  return 0.5 * (model.r_sole_placement(now())[3][4] + model.l_sole_placement(now())[3][4])
end

-- The box (world x, y) of the CoP that soles side by side, axes along the world's, can give
-- together inside the constrained stage's cones (constrained_inverse_dynamics.hpp), the
-- ground carrying `weight` N (m g: the law's CoP is that of m g). centres: each sole
-- rectangle's centre {x, y} in the world. cone: {length, width (the stage's rectangle, its
-- margins taken off), cop_region ("rectangle" or "diamond"), min_normal_force, min_corner_force
-- (diamond only)}. Along an axis a sole carrying f reaches its rectangle's half-extent H from
-- its centre, or on the diamond H (1 - 4 f_c / f) (its corner forces f/4 (1 +- p_x/X +- p_y/Y)
-- >= f_c, the other coordinate at the centre); each sole carries at least f_lo =
-- max(f_min, 4 f_c), so the sum of f_s p_s, linear in the split, is largest with all the
-- rest on the farthest sole: p = (sum_s f_s (c_s + H) - n 4 H f_c) / F (docs/hqp.md sec. 6.19).
function capture.cop_reach(centres, cone, weight)
  local n = #centres
  local f_c = cone.cop_region == "diamond" and (cone.min_corner_force or 0) or 0
  local f_lo = math.max(cone.min_normal_force or 0, 4 * f_c)
  if not (weight > n * f_lo) then
    error(string.format("capture.cop_reach: %d soles need %g N at least each, more than the %g N they carry", n, f_lo,
                        weight), 2)
  end
  local reach = {}
  for axis, half in ipairs{cone.length / 2, cone.width / 2} do
    for side, d in ipairs{-1, 1} do
      local far = 1  -- the sole farthest along d takes what the others need not carry
      for s = 2, n do if d * centres[s][axis] > d * centres[far][axis] then far = s end end
      local sum = 0
      for s = 1, n do
        local f = s == far and weight - (n - 1) * f_lo or f_lo
        sum = sum + f * (d * centres[s][axis] + half) - 4 * half * f_c
      end
      reach[2 * (axis - 1) + side] = d * sum / weight
    end
  end
  return reach
end

-- The constrained stage's cone as capture.cop_reach reads it, from its parameters, and the
-- rectangles' centres in the world from the model's placements now.
local function stage_reach(model, sot)
  local centres = {}
  for s, f in ipairs{"r_sole", "l_sole"} do
    local P = model[f .. "_placement"](now())
    local lx, ly = sot.sole_center_x, sot.sole_center_y
    centres[s] = {P[1][4] + P[1][1] * lx + P[1][2] * ly, P[2][4] + P[2][1] * lx + P[2][2] * ly}
  end
  return capture.cop_reach(centres, {length = sot.sole_length, width = sot.sole_width, cop_region = sot.cop_region,
                                     min_normal_force = sot.min_normal_force, min_corner_force = sot.min_corner_force},
                           model:mass() * 9.81)
end

-- Puts the law in place of the CoM feature's ddx_ref on c.sot; returns the entity and
-- {hull =, reach =, support =, reach_margin =} (world boxes: the soles' hull, the stage's
-- CoP reach or nil, the law's box; the margin kept inside the reach, 0: none).
-- options: gain (k, 1/s; default 10), margin (m, the box shrunk on every side; default 0.02),
-- reach_margin (m, on the constrained stage the box is kept this far inside the CoP its
-- cones reach; default 0.002; 0: the hull less margin alone, as before session 17).
function capture.com_law(c, options)
  options = options or {}
  local model, sot, com = c.model, c.sot, c.com
  local margin = options.margin or 0.02
  local box = capture.support_box(model)
  local support = {box[1] + margin, box[2] - margin, box[3] + margin, box[4] - margin}
  local reach_margin = options.reach_margin or 0.002
  local reach = sot.constrained and stage_reach(model, sot) or nil
  if reach and reach_margin > 0 then
    for i = 1, 3, 2 do
      support[i] = math.max(support[i], reach[i] + reach_margin)
      support[i + 1] = math.min(support[i + 1], reach[i + 1] - reach_margin)
    end
  end
  if support[1] > support[2] or support[3] > support[4] then
    error(string.format("capture.com_law: a margin of %g m (%g m inside the stage's CoP reach) leaves no support " ..
                        "(box x [%g, %g], y [%g, %g]): give a smaller margin or reach_margin", margin,
                        reach and reach_margin or 0, box[1], box[2], box[3], box[4]), 2)
  end
  local c0 = model.com(now())
  local cp = new("CapturePointCom", "cp", {com_height = c0[3] - ground_height(model), gain = options.gain or 10.0,
                                           kp_z = com.kp, kd_z = com.kd, support = support})
  plug(model.com, cp.com)
  plug(model.Jcom, cp.J)
  plug(c.robot.v, cp.dq)
  cp.com_ref = com.p_ref(now())  -- where the CoM feature holds it (where it settled)
  unplug(sot.com_ddx_ref)
  plug(cp.ddx_ref, sot.com_ddx_ref)
  if options.angular_momentum then
    local am = capture.angular_momentum_on_chest_level(c, options.angular_momentum)
    -- the CoM's acceleration then keeps the CoP where the law puts it while L is damped
    cp.mass = model:mass()
    plug(am.ddx_ref, cp.angular_momentum_rate)
  end
  return cp, {hull = box, reach = reach, support = support, reach_margin = reach and reach_margin or 0}
end

-- The chest's level holds the centroidal angular momentum L instead: L' = -k L (a
-- TaskFeature of kind "orientation" on the model's centroidal momentum matrix Ag gives its
-- angular rows 3-5 and, with kp = 0 and the placement at its reference, ddx_ref = -kd L).
-- Without it the lower levels' accelerations (the posture's PD, reacting to the push)
-- make angular momentum, which moves the CoP away from where the law asks it. The
-- posture, below, still holds the chest joints. Returns the feature.
function capture.angular_momentum_on_chest_level(c, k)
  local am = new("TaskFeature", "angular_momentum", {kind = "orientation", kp = 0, kd = k})
  plug(c.model.Ag, am.J)
  plug(c.model.dAg_v, am.drift)
  plug(c.robot.v, am.dq)
  for _, input in ipairs{"chest_J", "chest_drift", "chest_ddx_ref"} do unplug(c.sot[input]) end
  plug(am.task_J, c.sot.chest_J)
  plug(am.task_drift, c.sot.chest_drift)
  plug(am.ddx_ref, c.sot.chest_ddx_ref)
  c.angular_momentum = am
  return am
end

return capture
