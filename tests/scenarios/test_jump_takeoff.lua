-- The jump's take-off (issue 16 item 6, scripts/wholebody/jump.lua, docs/hqp.md sec. 6.11),
-- checked on the traces, not on jump.lua's own figures:
--   1. continuity: with the default take-off (the unload, then the blended release) the
--      whole-body torque reference of every leg joint changes by at most 10 % of that
--      joint's take-off torque (and 5 N m) from one 1 ms row to the next, from 20 ms before
--      the take-off starts to 50 ms after the release; the old switch (takeoff=switch) is
--      caught by the same check (a step of > 30 N m), so the check can fail;
--   2. the ramp against its closed form: the CoM reference's acceleration is the thrust's
--      constant a, then over the unload a + (-g - a) s (s = (t - t_u) / T_u), the CoM
--      reference rises by the stroke from the thrust's start to the release, and each
--      sole's normal-force bound (traced) is f0 (1 - s), 0 at the release;
--   3. the simulator's ground forces (its corners' point_forces) inside the floor's
--      friction cone and the CoP inside the soles, on the loaded soles.
-- Not timed. Run by ctest as: sotvsa tests/scenarios/test_jump_takeoff.lua <sotvsa> <out_dir>
local sotvsa, out = arg[1], arg[2]
assert(sotvsa and out, "usage: sotvsa tests/scenarios/test_jump_takeoff.lua <sotvsa binary> <out_dir>")
local checks = dofile("tests/scenarios/jump_checks.lua")
local check, finish = checks.tally()

local csv, metrics = checks.csv, checks.metrics
local function jump(name, options)
  local dir = out .. "/" .. name
  local ok = checks.run(sotvsa, "scripts/wholebody/jump.lua", dir, options)
  check(ok, "jump.lua " .. options .. " ran to its end (" .. dir .. ".log)")
  return dir, metrics(dir)
end

-- The largest 1 ms change of each leg joint's reference around the take-off, and its share
-- of that joint's largest |reference| there.
local function steps(dir, m)
  local col, rows = csv(dir .. "/jump.csv")
  local t0, t1 = m.takeoff_start - 0.02, m.phase_4_flight + 0.05
  local worst, worst_share = 0, 0
  for a = 0, 11 do
    local c = col[string.format("sot.tau[%d]", a)]
    local prev, step, scale = nil, 0, 1
    for _, r in ipairs(rows) do
      local t = r[col.time]
      if t >= t0 - 1e-9 and t <= t1 + 1e-9 then
        if prev then step = math.max(step, math.abs(r[c] - prev)) end
        scale = math.max(scale, math.abs(r[c]))
        prev = r[c]
      end
    end
    worst, worst_share = math.max(worst, step), math.max(worst_share, step / scale)
  end
  return worst, worst_share, col, rows
end

local g = 9.81
local ramp_dir, ramp = jump("ramp", "")
-- the old take-off on the equality stage (docs/hqp.md 6.11): on the constrained stage the
-- torque-rate level (6.14) bounds the switch's step too, at 9.4 N m a ms
local switch_dir, switch = jump("switch", "takeoff=switch constrained=0")

-- 1. continuity
local step, share, col, rows = steps(ramp_dir, ramp)
check(share <= 0.10 and step <= 5.0, string.format("default take-off: largest 1 ms change of a leg torque reference %.2f N m, " ..
                                                   "%.1f %% of its joint's take-off torque (<= 10 %%, 5 N m)", step, 100 * share))
local old_step = steps(switch_dir, switch)
check(old_step > 30, string.format("takeoff=switch: the same check sees its step (%.1f N m > 30)", old_step))

-- 2. the ramp's closed form, on the traced references. The whole-body stage has its rate
-- group (1 kHz, 1 ms latency): the row at time t holds what the group computed at its tick
-- t - 1 ms, so each row is compared with the closed form at tau = t - lag.
local lag = 1e-3
local a, T_u, t_u, t_r = ramp.thrust_acceleration, ramp.unload_duration, ramp.takeoff_start, ramp.phase_4_flight
check(a and T_u and math.abs(t_r - t_u - T_u) < 1.5e-4, string.format("the unload lasts %.4f s (%.4f asked)", t_r - t_u, T_u or -1))
local f0 = ramp.unload_bound_start
local ca, cp, cb = col["com_path.a[2]"], col["com_path.p[2]"], col["takeoff_bound.p[0]"]
check(ca and cp and cb, "jump.csv traces com_path.a, com_path.p and takeoff_bound.p")
local v_to = math.sqrt(2 * g * 0.10)  -- jump.lua's default height
local err_a, err_f, n_unload, n_thrust, z_thrust0, p_end, err_v = 0, 0, 0, 0, nil, {}, 0
local t_thrust = ramp.phase_3_thrust
local flight_rows = {}
for _, r in ipairs(rows) do
  local tau = r[col.time] - lag
  if math.abs(tau - t_thrust) < 5e-5 then z_thrust0 = r[cp] end  -- the thrust's start: the crouch's end
  if tau > t_thrust + 1e-9 and tau < t_u - 1e-9 then
    err_a = math.max(err_a, math.abs(r[ca] - a))
    n_thrust = n_thrust + 1
  end
  if tau > t_u + 1e-9 and tau < t_r - 1e-9 then
    local s = (tau - t_u) / T_u
    err_a = math.max(err_a, math.abs(r[ca] - (a + (-g - a) * s)))
    err_f = math.max(err_f, math.abs(r[cb] - f0 * (1 - s)))
    n_unload = n_unload + 1
  end
  if tau > t_r + 1e-9 and tau < ramp.phase_5_landing - 1e-9 then
    -- the soles' bound as the stage takes it (below 0: 0), and the CoM reference past the
    -- unload's end: p_end + v_to (tau - t_r) (HermiteSegment goes on at its end velocity)
    err_f = math.max(err_f, math.max(r[cb], 0))
    flight_rows[#flight_rows + 1] = {tau, r[cp]}
  end
end
check(n_thrust >= 100 and n_unload >= 25, string.format("%d rows in the thrust, %d in the unload", n_thrust, n_unload))
check(err_a < 1e-9 * (a + g), string.format("CoM reference acceleration: a = %.4f m/s^2 in the thrust, then linear to -g " ..
                                            "over the unload (largest error %.2e)", a, err_a))
check(err_f < 1e-9 * f0, string.format("the soles' bound: %.1f N (1 - s) over the unload, then 0 (largest error %.2e N)", f0,
                                       err_f))
local r1, r2 = flight_rows[1], flight_rows[#flight_rows]
local v = (r2[2] - r1[2]) / (r2[1] - r1[1])
local rise = r1[2] - v * (r1[1] - t_r) - (z_thrust0 or 0)
check(math.abs(v - v_to) < 1e-6, string.format("the CoM reference leaves the unload at v_to (%.6f of %.6f m/s)", v, v_to))
-- to one tick at v_to: the phases switch at whole ticks (the thrust lasts T_main rounded to
-- 0.1 ms; the unload chains from the thrust's segment at that tick, its end passed by < 1 tick)
check(z_thrust0 and math.abs(rise - 0.15) < v_to * 1e-4,
      string.format("the CoM reference rises by the stroke from the thrust's start to the release (%.6f of 0.15 m, " ..
                    "to one tick at v_to)", rise))

-- 3. the ground forces, the simulator's (point_forces and contacts at 10 kHz, jump_force.csv):
-- from the crouch on, on every sole carrying more than 2 % of the weight, outside the
-- touchdown's first 5 ms and the lift-off (first corner off to the flight), every corner
-- above 5 N inside the floor's friction cone (|f_t| < 0.8 f_n: not slipping), every corner
-- of the sole down and its CoP (from the corners' normal forces at their places) inside
-- the sole's rectangle
do
  local fcol, frows = csv(ramp_dir .. "/jump_force.csv")
  local weight = 58.0 * g  -- HRP-2's model: 57.99 kg
  local t_lift, t_land, t_crouch = ramp.t_lift, ramp.t_land, ramp.phase_2_crouch
  local first_off
  for _, r in ipairs(frows) do
    local t = r[fcol.time]
    if t >= t_thrust and t < t_lift then
      for k = 0, 7 do if r[fcol["robot.contacts[" .. k .. "]"]] == 0 then first_off = first_off or t end end
    end
  end
  first_off = first_off or t_lift
  local seen = checks.cones(fcol, frows, weight, function(t)
    local apart = (t >= first_off - 1e-9 and t < t_lift - 1e-9) or (t >= t_land - 1e-9 and t < t_land + 0.005 - 1e-9)
    return t >= t_crouch and not apart
  end)
  local worst_ratio, least_margin, tipped, loaded = seen.ratio, seen.margin, seen.tipped, seen.loaded
  check(loaded > 20000, string.format("%d loaded sole samples from the crouch on (lift-off apart: %.1f ms)", loaded,
                                      1e3 * (t_lift - first_off)))
  check(worst_ratio < 0.8 - 1e-3, string.format("every loaded corner's |f_t| / f_n at most %.3f (< 0.8, the floor's mu)",
                                                worst_ratio))
  check(least_margin > 0 and tipped == 0, string.format("every loaded sole flat, its CoP at least %.1f mm inside it",
                                                       1e3 * least_margin))
  check(ramp.cone_held == 1 and math.abs(ramp.cone_friction_corner - worst_ratio) < 1e-9,
        "jump.lua's cone figures say the same")
end
check(ramp.ends_standing == "true" or ramp.ends_standing == 1, "it lands and ends standing")

finish()
