-- The capture-point law's box inside the CoP the constrained stage can give, and the pulse
-- it removes (docs/hqp.md sec. 6.19; issue 15).
--   1. capture.cop_reach (the closed form) against an enumeration: each sole's CoP searched
--      where the corner forces of a rigid foot on its 4 corners allow it (rectangle: the
--      bilinear corner shares >= 0; diamond: the 4-spring corner forces f/4 (1 +- p_x/X +-
--      p_y/Y) >= f_c), the soles' split of the weight on a grid with each f_z >= f_min; the
--      largest and least total CoP along x and y, to 1e-9 m.
--   2. The regression's 150 N capture-point push (balance_capture_point's options): the CoP
--      the law asks inside that enumerated reach less 1.5 mm in every row; the angular
--      momentum's level (below the CoM's) exact in every row (its residual <= 1e-9 N m: the
--      law's CoP is one the soles can give with L' = -3 L); the exact optimum continuous: the
--      torque-rate level never binds and no joint's torque moves more in 1 ms than a MACCEPA
--      knee follows from rest at the motor size before session 16 (K A1 (L^2 + (L + p)^2) / 2,
--      docs/hqp.md sec. 6.12: 3.06 N m); every corner of both soles down from the push on (the
--      simulator's contacts); the run's own checks pass.
--   3. The same push with cp_reach_margin=0 (the law's box 0.13 mm inside the reach, as
--      before): the angular momentum's level goes infeasible and the torque steps beyond that
--      bound: the checks of 2 see the pulse.
-- Not timed. Run by ctest as:
--   sotvsa tests/scenarios/test_capture_point_reach.lua <sotvsa> <out_dir>
local sotvsa, out = arg[1], arg[2]
assert(sotvsa and out, "usage: sotvsa tests/scenarios/test_capture_point_reach.lua <sotvsa binary> <out_dir>")
local checks = dofile("tests/scenarios/jump_checks.lua")
local capture = dofile("scripts/wholebody/capture_point.lua")
local check, finish = checks.tally()

-- 1. The reach against the enumeration.
-- Whether a sole carrying f can have its CoP at (px, py) about its rectangle's centre.
local function sole_allows(cone, f, px, py)
  local X, Y = cone.length / 2, cone.width / 2
  if f < (cone.min_normal_force or 0) - 1e-12 then return false end
  for _, sx in ipairs{-1, 1} do
    for _, sy in ipairs{-1, 1} do
      local corner
      if cone.cop_region == "diamond" then
        corner = f / 4 * (1 + sx * px / X + sy * py / Y) - (cone.min_corner_force or 0)
      else
        corner = f / 4 * (1 + sx * px / X) * (1 + sy * py / Y)
      end
      if corner < -1e-9 then return false end
    end
  end
  return true
end
-- The least and largest total CoP along x and y: {x_min, x_max, y_min, y_max}. Each sole's
-- own extremes at a load f: along each of 101 lines of the other coordinate across the
-- rectangle, the feasible stretch's end by bisection from the centre (the allowed set is
-- convex and holds the centre); then the soles' split of the weight on a grid of 51.
local function sole_extremes(cone, f)
  local half = {cone.length / 2, cone.width / 2}
  local e = {0, 0, 0, 0}
  local lines = 100
  for axis = 1, 2 do
    local other = 3 - axis
    for k = 0, lines do
      local q = -half[other] + 2 * half[other] * k / lines
      for side, d in ipairs{-1, 1} do
        local function allows(p)
          if axis == 1 then return sole_allows(cone, f, d * p, q) end
          return sole_allows(cone, f, q, d * p)
        end
        if allows(0) then
          local lo, hi = 0, half[axis]
          if allows(hi) then lo = hi end
          for _ = 1, 50 do
            if hi - lo <= 1e-12 then break end
            local mid = 0.5 * (lo + hi)
            if allows(mid) then lo = mid else hi = mid end
          end
          local i = 2 * (axis - 1) + side
          e[i] = (side == 1) and math.min(e[i], -lo) or math.max(e[i], lo)
        end
      end
    end
  end
  return e
end
local function enumerated_reach(centres, cone, weight)
  local splits = 50
  local best = {math.huge, -math.huge, math.huge, -math.huge}
  local lo = cone.min_normal_force or 0
  for k = 0, splits do
    local f1 = lo + (weight - 2 * lo) * k / splits
    local f = {f1, weight - f1}
    local e = {sole_extremes(cone, f[1]), sole_extremes(cone, f[2])}
    for i = 1, 4 do
      local axis = (i <= 2) and 1 or 2
      local p = (f[1] * (centres[1][axis] + e[1][i]) + f[2] * (centres[2][axis] + e[2][i])) / weight
      best[i] = (i % 2 == 1) and math.min(best[i], p) or math.max(best[i], p)
    end
  end
  return best
end

local golden_cone = {length = 0.03, width = 0.096, cop_region = "rectangle", min_normal_force = 80}
local cases = {
  {what = "balance_capture_point's cone (rectangle 30 x 96 mm, f_z >= 80 N)", centres = {{0.0245, -0.06}, {0.0245, 0.06}},
   cone = golden_cone, weight = 568.98},
  {what = "the default stage's cone (diamond on the whole sole, f_z >= 40 N, corners >= 7.5 N)",
   centres = {{0.0245, -0.06}, {0.0245, 0.06}},
   cone = {length = 0.23, width = 0.136, cop_region = "diamond", min_normal_force = 40, min_corner_force = 7.5},
   weight = 568.98},
  {what = "a staggered stance (diamond, f_z >= 80 N, corners >= 10 N)", centres = {{0.05, -0.07}, {-0.03, 0.05}},
   cone = {length = 0.23, width = 0.136, cop_region = "diamond", min_normal_force = 80, min_corner_force = 10},
   weight = 500},
}
for _, c in ipairs(cases) do
  local closed, enumerated = capture.cop_reach(c.centres, c.cone, c.weight), enumerated_reach(c.centres, c.cone, c.weight)
  local worst = 0
  for i = 1, 4 do
    local outward = (i % 2 == 0) and (enumerated[i] - closed[i]) or (closed[i] - enumerated[i])
    check(math.abs(outward) <= 1e-9,
          string.format("%s: reach edge %d %.6f m, enumerated %.6f m", c.what, i, closed[i], enumerated[i]))
    worst = math.max(worst, math.abs(outward))
  end
  print(string.format("     (largest difference from the enumeration %.2e m)", worst))
end
do  -- the default stage's y edge: 15.6 mm inside the hull (0.128 m), docs/hqp.md sec. 6.13
  local r = capture.cop_reach(cases[2].centres, cases[2].cone, cases[2].weight)
  check(math.abs(0.128 - r[4] - 0.0156) < 5e-4, string.format("the default stage's reach %.1f mm inside the hull (6.13: 15.6)",
                                                              1e3 * (0.128 - r[4])))
end
do
  local ok, err = pcall(capture.cop_reach, cases[1].centres, golden_cone, 150)
  check(not ok and tostring(err):find("more than the 150 N they carry", 1, true),
        "a weight below the soles' floors is refused, and the message says why: " .. tostring(err))
end

-- 2 and 3. The 150 N push.
local options = "constrained min_normal_force=80 sole_margin=0.02 sole_margin_x=0.1 capture_point cp_margin=0.037 " ..
                "angular_momentum=3 contact_check torque_steps"
local function balance(name, extra)
  local dir = out .. "/" .. name
  return dir, checks.run(sotvsa, "scripts/wholebody/balance.lua", dir, "1.5 150 " .. options .. " " .. extra)
end
-- the soles' centres from the run's hull line (HRP-2's sole: 0.23 x 0.136 m)
local function sole_centres(dir)
  local f = assert(io.open(dir .. ".log"))
  local log = f:read("a")
  f:close()
  local x0, x1, y0, y1 = log:match("the soles' hull x %[([-%d.]+), ([-%d.]+)%] y %[([-%d.]+), ([-%d.]+)%]")
  local weight = tonumber(log:match("reach for m g = ([%d.]+) N"))
  assert(x0 and weight, "no hull or weight line in " .. dir .. ".log")
  local xc = 0.5 * (tonumber(x0) + tonumber(x1))
  return {{xc, tonumber(y0) + 0.068}, {xc, tonumber(y1) - 0.068}}, weight
end
-- knee step bound from rest at the former motor size (6.12): K A1 (L^2 + (L + p)^2) / 2
local knee_step = 235 * 2000 * ((2e-3) ^ 2 + (3e-3) ^ 2) / 2
local function judged(dir)
  local col, rows = checks.csv(dir .. "/balance.csv")
  local t_switch = 1.0
  local seen = {residual = 0, binding = 0, step = 0, step_joint = 0, cop_beyond = -math.huge, rows = 0}
  local centres, weight = sole_centres(dir)
  local reach = enumerated_reach(centres, golden_cone, weight)
  local previous
  for _, r in ipairs(rows) do
    if r[col.time] > t_switch + 1e-9 then
      seen.rows = seen.rows + 1
      seen.residual = math.max(seen.residual, r[col["sot.chest_residual"]])
      if r[col["sot.torque_rate_binding"]] > 0 then seen.binding = seen.binding + 1 end
      for i, axis in ipairs{0, 1} do
        local p = r[col[string.format("cp.cop[%d]", axis)]]
        seen.cop_beyond = math.max(seen.cop_beyond, reach[2 * i - 1] - p, p - reach[2 * i])
      end
      if previous then
        for a = 0, 29 do
          local d = math.abs(r[col[string.format("sot.tau[%d]", a)]] - previous[col[string.format("sot.tau[%d]", a)]])
          if d > seen.step then seen.step, seen.step_joint = d, a + 1 end
        end
      end
      previous = r
    end
  end
  return seen
end

local dir, ok = balance("reach", "")
check(ok, "balance.lua at 150 N with the law's box inside the reach ran to its end: it stands, its CoM came back (" ..
          dir .. ".log)")
local now = judged(dir)
check(now.rows > 1000, string.format("%d rows of 1 ms after the switch", now.rows))
check(now.cop_beyond <= -1.5e-3, string.format("the law's CoP at least 1.5 mm inside the enumerated reach in every row " ..
                                               "(closest %.2f mm)", -1e3 * now.cop_beyond))
check(now.residual <= 1e-9, string.format("the angular momentum's level exact in every row (largest residual %.2e N m)",
                                          now.residual))
check(now.binding == 0, string.format("the torque-rate level never binds (%d rows)", now.binding))
check(now.step <= knee_step, string.format("largest 1 ms torque step %.3f N m (joint %d) <= a MACCEPA knee's from rest " ..
                                           "at 2000 rad/s^2, %.3f N m", now.step, now.step_joint, knee_step))
do  -- the simulator's corners from the push's onset (1.3 s: 0.3 s after the switch)
  local col, rows = checks.csv(dir .. "/contacts.csv")
  local _, weight = sole_centres(dir)
  local function from_the_push(t) return t >= 1.3 - 1e-9 end
  local seen = checks.cones(col, rows, weight, from_the_push)
  local counted = 0
  for _, r in ipairs(rows) do
    if from_the_push(r[col.time]) then counted = counted + 1 end
  end
  check(counted > 0 and seen.loaded == 2 * counted, string.format("both soles loaded in every row from the push on " ..
                                                                  "(%d of %d)", seen.loaded, 2 * counted))
  check(seen.tipped == 0, string.format("every corner of both soles down from the push on (%d of %d sole rows with " ..
                                        "one off)", seen.tipped, seen.loaded))
end

local old_dir, old_ran = balance("at_the_reach", "cp_reach_margin=0")
check(old_ran, "balance.lua at 150 N with cp_reach_margin=0 ran to its end (" .. old_dir .. ".log)")
local old = judged(old_dir)
check(old.cop_beyond > -1.5e-3, string.format("cp_reach_margin=0: the law's CoP within 1.5 mm of the reach (closest " ..
                                              "%.2f mm)", -1e3 * old.cop_beyond))
check(old.residual > 1e-6, string.format("cp_reach_margin=0: the angular momentum's level infeasible (largest residual " ..
                                         "%.3g N m)", old.residual))
check(old.step > knee_step, string.format("cp_reach_margin=0: the pulse, a 1 ms step of %.2f N m (joint %d) > %.3f N m",
                                          old.step, old.step_joint, knee_step))
finish()
