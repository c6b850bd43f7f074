-- Did the feet hold during a push? Judged from the simulator's own contact data, not the
-- whole-body stage's: every sole corner's ground force and contact flag
-- (WholeBodySimulator.point_forces, .contacts) and each sole's tangential displacement
-- (its frame, from the simulator's configuration, against where it stood at the start).
--
--   local pc = dofile("scripts/wholebody/push_contact.lua")
--   local w = pc.watch(robot, out)     -- before the run: traces <out>/contacts.csv (1 ms)
--   run{...}; w.tracer:close()
--   local v = w.judge(push_tick, robot) -- v.survived, v.figures ({name, value, unit, doc}), v.summary
--
-- The feet held when, from the push's onset to the end of the run:
--   no tipping   every corner stays in contact and each sole's normal force stays above
--                pc.min_sole_force (2 % of the weight: the sole is about to lift below it);
--   no slipping  each sole's tangential displacement stays below pc.max_slip (1 mm: the
--                corners' anchor springs, 2e5 N/m each, stretch 0.3 mm under a 250 N
--                sideways load without slipping; a slip drags them further).
-- Also measured (not judged): each sole's CoP margin, the least distance of the simulator's
-- CoP (WholeBodySimulator.cops) to its sole rectangle's edges (world axes, the soles flat
-- as they stood at the start), and the least corner force (what the diamond CoP rows keep
-- above a floor, docs/hqp.md sec. 6.13).
local pc = {min_sole_fraction = 0.02, max_slip = 1e-3}

local soles = {"r_sole", "l_sole"}

function pc.watch(robot, out)
  local w = {file = out .. "/contacts.csv"}
  -- the soles' frames from the simulator's configuration (base group, no controller signal)
  local feet = new("RobotDynamics", "contact_feet", {urdf = "scripts/models/hrp2_vsa.urdf"})
  for _, f in ipairs(soles) do feet:add_frame(f) end
  plug(robot.q, feet.q)
  plug(robot.v, feet.v)
  -- a "position" TaskFeature's error is p_ref - p: the sole's displacement from p_ref
  local traced = {name = "trace_contacts", file = w.file, decimation = 10, robot.point_forces, robot.contacts,
                  robot.cops}
  for _, f in ipairs(soles) do
    local d = new("TaskFeature", "slip_" .. f, {kind = "position", kp = 0, kd = 0})
    plug(feet[f .. "_J"], d.J)
    plug(feet[f .. "_dJv"], d.drift)
    plug(robot.v, d.dq)
    plug(feet[f .. "_placement"], d.placement)
    d.placement_ref = feet[f .. "_placement"](now())
    traced[#traced + 1] = d.error
  end
  w.tracer = trace(traced)
  -- the linear inverted pendulum this stance compares with (docs/hqp.md sec. 6.8): the
  -- robot's mass, its CoM height above the soles, the distance from the CoM to the support's
  -- edge along +y (the push's direction), all from the simulator now
  local capture = dofile("scripts/wholebody/capture_point.lua")
  local box = capture.support_box(feet)
  -- each sole's rectangle in world x, y as it stands now (the CoP margin's reference)
  w.soles = {}
  for s, f in ipairs(soles) do w.soles[s] = capture.support_box(feet, capture.sole, {f}) end
  local c0 = robot.com(now())
  local ground = 0.5 * (feet.r_sole_placement(now())[3][4] + feet.l_sole_placement(now())[3][4])
  w.lip = {mass = feet:mass(), com_height = c0[3] - ground, edge_distance = box[4] - c0[2]}
  w.judge = function(push_tick, rb)
    local v = pc.judge(w.file, push_tick, rb, w.soles)
    table.insert(v.figures, {"lip_mass", w.lip.mass, "kg", "the robot's mass"})
    table.insert(v.figures, {"lip_com_height", w.lip.com_height, "m", "the CoM's height above the soles at the switch"})
    table.insert(v.figures, {"lip_edge_distance", w.lip.edge_distance, "m",
                             "from the CoM to the support's edge along the push (+y) at the switch"})
    return v
  end
  return w
end

-- The verdict from the trace, over the rows from push_tick on; sole_boxes ({x_min, x_max,
-- y_min, y_max} per sole, world) gives the CoP margins.
function pc.judge(file, push_tick, robot, sole_boxes)
  local weight = 0
  do
    local w = robot.foot_wrenches(now())
    weight = w[3] + w[9]
  end
  local min_force = pc.min_sole_fraction * weight
  local f = assert(io.open(file), "cannot read " .. file)
  local col, i = {}, 0
  for name in f:read("l"):gmatch("[^,]+") do
    i = i + 1
    col[name] = i
  end
  local npoints = 0
  while col["robot.contacts[" .. npoints .. "]"] do npoints = npoints + 1 end
  local per_sole = npoints // 2
  local min_fz, lift_rows, max_slip, first_lift = {math.huge, math.huge}, 0, 0, nil
  local cop_margin, min_corner = {math.huge, math.huge}, math.huge
  local rows = 0
  for line in f:lines() do
    local r = {}
    for x in line:gmatch("[^,]+") do r[#r + 1] = tonumber(x) end
    if r[col.tick] >= push_tick then
      rows = rows + 1
      local lifted = false
      for s = 1, 2 do
        local fz = 0
        for k = (s - 1) * per_sole, s * per_sole - 1 do
          local fk = r[col["robot.point_forces[" .. (3 * k + 2) .. "]"]]
          fz = fz + fk
          min_corner = math.min(min_corner, fk)
          if r[col["robot.contacts[" .. k .. "]"]] < 0.5 then lifted = true end
        end
        min_fz[s] = math.min(min_fz[s], fz)
        if sole_boxes and col["robot.cops[" .. (3 * s - 3) .. "]"] then
          local b = sole_boxes[s]
          local px, py = r[col["robot.cops[" .. (3 * s - 3) .. "]"]], r[col["robot.cops[" .. (3 * s - 2) .. "]"]]
          -- a lifted sole has no CoP: its margin is 0 (a corner off already says it)
          local m = fz > 0 and math.min(px - b[1], b[2] - px, py - b[3], b[4] - py) or 0
          cop_margin[s] = math.min(cop_margin[s], m)
        end
        local dx = r[col["slip_" .. soles[s] .. ".error[0]"]]
        local dy = r[col["slip_" .. soles[s] .. ".error[1]"]]
        max_slip = math.max(max_slip, math.sqrt(dx * dx + dy * dy))
      end
      if lifted then
        lift_rows = lift_rows + 1
        first_lift = first_lift or r[col.tick]
      end
    end
  end
  f:close()
  assert(rows > 0, "no row of " .. file .. " from tick " .. push_tick .. " on")
  local tipped = lift_rows > 0 or math.min(min_fz[1], min_fz[2]) < min_force
  local slipped = max_slip > pc.max_slip
  local v = {survived = not tipped and not slipped, tipped = tipped, slipped = slipped}
  v.figures = {
    {"feet_held", v.survived, "", "1: no corner lifted, each sole above 2 % of the weight, no slip (simulator's contacts)"},
    {"min_sole_force_r", min_fz[1], "N", "r_sole's least normal force from the push on"},
    {"min_sole_force_l", min_fz[2], "N", "l_sole's least normal force from the push on"},
    {"corner_lift_ms", lift_rows * 10 * dt() * 1e3, "ms", "time with a sole corner off the ground (1 ms rows)"},
    {"max_slip_mm", 1e3 * max_slip, "mm", "largest tangential sole displacement"},
    {"min_corner_force", min_corner, "N", "least corner normal force from the push on"},
  }
  if sole_boxes then
    table.insert(v.figures, {"cop_margin_r_mm", 1e3 * cop_margin[1], "mm",
                             "r_sole's CoP: least distance to its rectangle's edges from the push on (simulator)"})
    table.insert(v.figures, {"cop_margin_l_mm", 1e3 * cop_margin[2], "mm", "the same for l_sole"})
  end
  v.summary = string.format("feet from the push on: %s; least sole force r %.1f N, l %.1f N (threshold %.1f N); " ..
                            "a corner off the ground %.0f ms%s; largest sole slip %.3f mm (threshold %.1f mm); " ..
                            "least corner force %.1f N; CoP margin r %.1f mm, l %.1f mm",
                            v.survived and "held" or ((tipped and "tipped" or "") .. (tipped and slipped and " and " or "")
                                                      .. (slipped and "slipped" or "")),
                            min_fz[1], min_fz[2], min_force, lift_rows * 10 * dt() * 1e3,
                            first_lift and string.format(" (first at %.3f s after the push)", (first_lift - push_tick) * dt()) or "",
                            1e3 * max_slip, 1e3 * pc.max_slip, min_corner, 1e3 * cop_margin[1], 1e3 * cop_margin[2])
  return v
end

return pc
