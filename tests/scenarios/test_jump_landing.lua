-- The jump's landing (issue 16, scripts/wholebody/jump.lua land_blend, docs/compliance.md
-- sec. 14), on the VSAs with the compliance stage (the paper's jump), checked on the traces,
-- not on jump.lua's own figures:
--   1. continuity: with the default landing (the stance torque blended in from the flight's
--      over land_blend = 5 ms) no leg joint's whole-body torque reference changes from one
--      1 ms row to the next, from 20 ms before the touchdown to 50 ms after it, by more than
--      the smoothstep's largest 1 ms step (s = 3u^2 - 2u^3 sampled every 1 ms of 5: 0.296) of
--      that joint's largest |reference| there; the old landing (land_blend=0: the stance
--      torque at once, its first solve made on the impact's state) is caught by the same
--      check (hip pitch 81 % at motor 1's 13 rad/s; 97 % at the former 6), so the check can fail;
--   2. the impact as the paper measures it (the largest torque reference and output in the
--      50 ms after the touchdown, the output's lag by cross-correlation over 0.2 s), both
--      legs: hip pitch output within 10 % of its reference, knee within 8 %, lag <= 15 ms
--      (the paper's figures), and jump.lua's figures say the same; the old landing's hip
--      spike is in its reference, which the hip follows at motor 1's 13 rad/s (the output
--      check failed it at 6 rad/s: 49 %), so its witness is that hip pitch reference's largest
--      1 ms change against the smoothstep's closed form (as in 1), on both legs;
--   3. the simulator's vertical ground force is m (g + c''_z) over the landing (Newton,
--      c''_z by central differences of the CoM velocity at 10 kHz, m from the forces at rest
--      at the end); the knee's reference reaches 90 % of its peak before the ground force
--      reaches 90 % of the plan m (g + a0) (a0 the landing cubic's first deceleration from the
--      touchdown state, 6 d / T^2 - 4 v0 / T): the reference carries the impact, the springs
--      follow; both times printed;
--   4. the simulator's ground forces (its corners' point_forces) inside the floor's friction
--      cone and the CoP inside the soles, from 5 ms after the touchdown to the end;
--   5. every leg joint's spring within 10 % of its K* at the touchdown (both legs), 0 MPC
--      faults, and it ends standing.
-- Not timed. Run by ctest as: sotvsa tests/scenarios/test_jump_landing.lua <sotvsa> <out_dir>
local sotvsa, out = arg[1], arg[2]
assert(sotvsa and out, "usage: sotvsa tests/scenarios/test_jump_landing.lua <sotvsa binary> <out_dir>")
local checks = dofile("tests/scenarios/jump_checks.lua")
local check, finish = checks.tally()

local csv = checks.csv
local function jump(name, options)
  local dir = out .. "/" .. name
  local ok = checks.run(sotvsa, "scripts/wholebody/jump.lua", dir, "actuators=vsa compliance " .. options)
  check(ok, "jump.lua actuators=vsa compliance " .. options .. " ran to its end (" .. dir .. ".log)")
  local col, rows = csv(dir .. "/jump.csv")
  return {dir = dir, m = checks.metrics(dir), col = col, rows = rows}
end
local leg = {"r_hip_yaw", "r_hip_roll", "r_hip_pitch", "r_knee", "r_ankle_pitch", "r_ankle_roll",
             "l_hip_yaw", "l_hip_roll", "l_hip_pitch", "l_knee", "l_ankle_pitch", "l_ankle_roll"}  -- hrp2.joints 1-12

-- The smoothstep's largest change between samples 1 ms apart over a blend of T s.
local function smoothstep_step(T)
  local n, worst = math.floor(T / 1e-3 + 0.5), 0
  local function s(u) return 3 * u * u - 2 * u * u * u end
  for k = 0, n - 1 do worst = math.max(worst, s((k + 1) / n) - s(k / n)) end
  return worst
end

-- 1. continuity: the largest 1 ms change of a leg joint's reference around the touchdown,
-- as a share of that joint's largest |reference| there (at least 1 N m); worst_step: the
-- worst leg joint's
local function joint_step(run, a)
  local t_land, c = run.m.t_land, run.col[string.format("sot.tau[%d]", a - 1)]
  local prev, step, scale = nil, 0, 1
  for _, r in ipairs(run.rows) do
    local t = r[run.col.time]
    if t >= t_land - 0.02 - 1e-9 and t <= t_land + 0.05 + 1e-9 then
      if prev then step = math.max(step, math.abs(r[c] - prev)) end
      scale = math.max(scale, math.abs(r[c]))
      prev = r[c]
    end
  end
  return step / scale
end
local function worst_step(run)
  local worst, joint = 0, nil
  for a, name in ipairs(leg) do
    local share = joint_step(run, a)
    if share > worst then worst, joint = share, name end
  end
  return worst, joint
end

local blended = jump("blended", "")
local old = jump("at_once", "land_blend=0")
local T = blended.m.landing_blend
check(T and math.abs(T - 0.005) < 1e-12, string.format("the default landing blends over %.4f s (5 ms at 1 kHz)", T or -1))
local bound = smoothstep_step(T)
local share, joint = worst_step(blended)
check(share <= bound, string.format("blended landing: largest 1 ms change of a leg torque reference %.1f %% of its joint's " ..
                                    "peak (%s; <= %.1f %%, the smoothstep's)", 100 * share, joint, 100 * bound))
local old_share, old_joint = worst_step(old)
check(old_share > bound, string.format("land_blend=0: the same check sees its step (%.1f %%, %s)", 100 * old_share, old_joint))

-- 2. the impact, from the 1 kHz rows: peaks over the 50 rows from the touchdown, the lag
-- (0..40 ms) that best aligns the output with the reference over 200 rows
local function impact(run, name)
  local a
  for i, j in ipairs(leg) do if j == name then a = i end end
  local rc, oc = run.col[string.format("sot.tau[%d]", a - 1)], run.col[string.format("vsa.tau[%d]", a - 1)]
  local ref, outv = {}, {}
  for _, r in ipairs(run.rows) do
    local t = r[run.col.time]
    if t >= run.m.t_land and t < run.m.t_land + 0.25 then ref[#ref + 1], outv[#outv + 1] = r[rc], r[oc] end
  end
  local pr, po = 0, 0
  for i = 1, 50 do
    if math.abs(ref[i]) > math.abs(pr) then pr = ref[i] end
    if math.abs(outv[i]) > math.abs(po) then po = outv[i] end
  end
  local lag, best = 0, math.huge
  for l = 0, 40 do
    local e = 0
    for i = 1, math.min(200, #ref - l) do e = e + (outv[i + l] - ref[i]) ^ 2 end
    if e < best then lag, best = l, e end
  end
  return pr, po, lag * 1e-3
end
for _, side in ipairs{"r", "l"} do
  for _, j in ipairs{{"hip_pitch", 0.10}, {"knee", 0.08}} do
    local name = side .. "_" .. j[1]
    local pr, po, lag = impact(blended, name)
    local err = math.abs(po - pr) / math.abs(pr)
    check(err <= j[2] and lag <= 0.015 + 1e-12,
          string.format("%s impact: output %.2f against a %.2f N m reference peak (error %.1f %% <= %.0f %%), lag %.0f ms " ..
                        "(<= 15)", name, po, pr, 100 * err, 100 * j[2], 1e3 * lag))
    local m = blended.m
    check(math.abs(m["impact_ref_" .. name] - pr) < 1e-9 and math.abs(m["impact_out_" .. name] - po) < 1e-9 and
          math.abs(m["impact_delay_" .. name] - lag) < 1e-9, "jump.lua's impact figures for " .. name .. " say the same")
  end
end
-- The old landing's hip spike is in its reference (the first stance solve, made on the
-- impact's state): the output check above cannot witness it at motor 1's 13 rad/s and
-- 4333 rad/s^2, whose hip follows the spike (it could at 6 rad/s: 49 %). The witness is the
-- hip pitch reference itself, each leg's, against the smoothstep's closed form.
for a, name in ipairs(leg) do
  if name:find("hip_pitch") then
    local hip_share = joint_step(old, a)
    local pr, po = impact(old, name)
    check(hip_share > bound and joint_step(blended, a) <= bound,
          string.format("land_blend=0: %s's reference jumps %.1f %% of its peak in 1 ms (> %.1f %%, the smoothstep's, " ..
                        "which the default landing's keeps; its output %.2f against %.2f N m, %.1f %% off)", name,
                        100 * hip_share, 100 * bound, po, pr, 100 * math.abs(po - pr) / math.abs(pr)))
  end
end

-- 3. the plan's deceleration against its closed form, and Newton on the simulator's force
local g = 9.81
do
  local fcol, frows = csv(blended.dir .. "/jump_force.csv")
  local t_land = blended.m.t_land
  -- the mass: the feet's load at rest over the last 0.1 s, over g
  local w, nw = 0, 0
  local t_end = frows[#frows][fcol.time]
  for _, r in ipairs(frows) do
    if r[fcol.time] > t_end - 0.1 then
      w, nw = w + r[fcol["robot.foot_wrenches[2]"]] + r[fcol["robot.foot_wrenches[8]"]], nw + 1
    end
  end
  local mass = w / nw / g
  check(math.abs(mass - 58.0) < 0.1, string.format("the robot's mass from the feet's load at rest: %.3f kg", mass))
  -- the plan: the landing segment starts at the flight's last tick (time -dt) from the CoM's
  -- state there, to standing (0 velocity) in `land` = 0.6 s: a(0) = 6 (p1 - p0) / T^2 - 4 v0 / T
  local z_stand, land = blended.m.z_stand, 0.6
  local t0 = blended.m.phase_5_landing
  local p0, v0
  for i, r in ipairs(frows) do
    if math.abs(r[fcol.time] - (t0 - 1e-4)) < 5e-6 then p0, v0 = r[fcol["robot.com[2]"]], r[fcol["robot.com_velocity[2]"]] end
  end
  local a0 = 6 * (z_stand - p0) / land ^ 2 - 4 * v0 / land
  local worst, n, plan = 0, 0, mass * (g + a0)
  local t_force, t_knee
  for i = 2, #frows - 1 do
    local t = frows[i][fcol.time]
    if t >= t_land + 0.005 - 1e-9 and t <= t_land + 0.2 + 1e-9 then
      local vz = fcol["robot.com_velocity[2]"]
      local acc = (frows[i + 1][vz] - frows[i - 1][vz]) / (frows[i + 1][fcol.time] - frows[i - 1][fcol.time])
      local fz = frows[i][fcol["robot.foot_wrenches[2]"]] + frows[i][fcol["robot.foot_wrenches[8]"]]
      worst, n = math.max(worst, math.abs(fz - mass * (g + acc))), n + 1
      if not t_force and fz >= 0.9 * plan then t_force = t - t_land end
    end
  end
  check(n > 1900 and worst < 0.01 * mass * g,
        string.format("the simulator's ground force is m (g + c''_z) over the landing (%d samples, worst %.2f N < 1 %% of m g)",
                      n, worst))
  local kc = blended.col["sot.tau[3]"]
  local knee_peak = select(1, impact(blended, "r_knee"))
  for _, r in ipairs(blended.rows) do
    local t = r[blended.col.time]
    if not t_knee and t >= t_land and math.abs(r[kc]) >= 0.9 * math.abs(knee_peak) then t_knee = t - t_land end
  end
  print(string.format("      the plan m (g + a0) = %.0f N; the knee's reference at 90 %% of its peak %.1f ms after the " ..
                      "touchdown, the simulator's ground force at 90 %% of the plan %.1f ms after it",
                      plan, 1e3 * (t_knee or -1), 1e3 * (t_force or -1)))
  check(t_knee and t_force and t_knee < t_force, "the reference leads the ground force (it carries the impact, the springs follow)")

  -- 4. the cones, from 5 ms after the touchdown to the end, on every sole carrying more
  -- than 2 % of the weight: every corner above 5 N inside mu = 0.8, every corner down, the
  -- CoP (from the corners' normal forces at their places) inside the sole's rectangle
  local seen = checks.cones(fcol, frows, mass * g, function(t) return t >= t_land + 0.005 - 1e-9 end)
  local loaded, worst_ratio, least_margin, tipped = seen.loaded, seen.ratio, seen.margin, seen.tipped
  check(loaded > 20000, string.format("%d loaded sole samples from 5 ms after the touchdown on", loaded))
  check(worst_ratio < 0.8 - 1e-3, string.format("every loaded corner's |f_t| / f_n at most %.3f (< 0.8, the floor's mu)",
                                                worst_ratio))
  check(least_margin > 0 and tipped == 0, string.format("every loaded sole flat, its CoP at least %.1f mm inside it",
                                                       1e3 * least_margin))
end

-- 5. the springs against K* at the touchdown (the first 1 kHz row from it), both legs
do
  local run, worst, at = blended, 0, nil
  for _, r in ipairs(run.rows) do
    if r[run.col.time] >= run.m.t_land - 1e-9 then
      for a = 0, 11 do
        local K, K_ref = r[run.col[string.format("vsa.stiffness[%d]", a)]], r[run.col[string.format("compliance.K[%d]", a)]]
        local e = math.abs(K - K_ref) / K_ref
        if e > worst then worst, at = e, leg[a + 1] end
      end
      break
    end
  end
  check(worst <= 0.10, string.format("every leg joint's spring within %.2f %% of its K* at the touchdown (worst %s; <= 10 %%)",
                                     100 * worst, at))
end
check(blended.m.mpc_faults == 0 and blended.m.sot_faults == 0, "0 MPC faults, 0 whole-body stage faults")
check(blended.m.ends_standing == 1 or blended.m.ends_standing == "true", "it lands and ends standing")

finish()
