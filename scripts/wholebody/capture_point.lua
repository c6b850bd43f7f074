-- The capture-point CoM law on the whole-body stage of hrp2.balance_controller: a
-- CapturePointCom (entities/sot, docs/hqp.md sec. 6.9) takes the CoM task's reference
-- acceleration from the capture point, with the CoP it asks for kept inside the two
-- soles' box less a margin; the height keeps the CoM feature's PD gains.
--
--   local capture = dofile("scripts/wholebody/capture_point.lua")
--   local cp = capture.com_law(c, {gain = 10, margin = 0.02})  -- c: hrp2.balance_controller's
--   capture.support_box(model, geometry[, frames]) -> {x_min, x_max, y_min, y_max} of both soles
--   (or of the soles named in frames, e.g. {"r_sole"}) [m]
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

-- Puts the law in place of the CoM feature's ddx_ref on c.sot; returns the entity.
-- options: gain (k, 1/s; default 10), margin (m, the box shrunk on every side; default 0.02).
function capture.com_law(c, options)
  options = options or {}
  local model, sot, com = c.model, c.sot, c.com
  local margin = options.margin or 0.02
  local box = capture.support_box(model)
  local support = {box[1] + margin, box[2] - margin, box[3] + margin, box[4] - margin}
  if support[1] > support[2] or support[3] > support[4] then
    error(string.format("capture.com_law: a margin of %g m leaves no support (box x [%g, %g], y [%g, %g])", margin,
                        box[1], box[2], box[3], box[4]), 2)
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
  return cp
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
