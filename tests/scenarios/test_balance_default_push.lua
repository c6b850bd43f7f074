-- balance.lua's default whole-body stage (stage=best since session 16, docs/hqp.md sec. 6.16)
-- holds the issue's push, 80 N on the waist for 0.1 s, that its old default (stage=equality)
-- loses: between the two stages' largest pushes held (48 N and 247 N, the push sweep).
-- The witness is the simulator's own contact data (contact_check's contacts.csv: every sole
-- corner's force and contact flag, each sole frame's displacement), read here, not
-- balance.lua's verdict:
--   the default: from the push's onset (the first row of balance.csv with the push's force,
--     robot.wrench) to the end, every corner of both soles down, each sole's resultant
--     inside the stage's friction cone (|f_t| / f_z < 0.5; the floor's is 0.8), each sole's
--     CoP inside its rectangle, no sole frame moved 1 mm; and the run's own checks pass (it
--     stands, its CoM comes back). A corner's own |f_t| / f_n is printed, not judged: the
--     diamond's corner floor (7.5 N) leaves the far sole's inner corners ~8 N, which the
--     sole's lateral load, shared by the corners' anchor springs, takes to the floor's 0.8
--     for ~15 ms without the sole moving (docs/hqp.md sec. 6.16);
--   the old default: a corner off the ground after the push's onset (it tips; it then falls).
-- Not timed. Run by ctest as:
--   sotvsa tests/scenarios/test_balance_default_push.lua <sotvsa> <out_dir>
local sotvsa, out = arg[1], arg[2]
assert(sotvsa and out, "usage: sotvsa tests/scenarios/test_balance_default_push.lua <sotvsa binary> <out_dir>")
local checks = dofile("tests/scenarios/jump_checks.lua")
local check, finish = checks.tally()
local csv = checks.csv
local force, mu_stage = 80, 0.5

local function balance(name, seconds, options)
  local dir = out .. "/" .. name
  return dir, checks.run(sotvsa, "scripts/wholebody/balance.lua", dir,
                         string.format("%g %g contact_check %s", seconds, force, options))
end

-- The push's onset, from the trace's own record of the applied wrench.
local function push_onset(dir)
  local col, rows = csv(dir .. "/balance.csv")
  for _, r in ipairs(rows) do
    if r[col["robot.wrench[1]"]] > 0.5 * force then return r[col.time] end
  end
  error("no row of " .. dir .. "/balance.csv carries the push")
end

-- The simulator's contacts from time t0 on: checks.cones (corners down, cones, CoP) and the
-- largest tangential displacement of a sole frame.
local function contacts(dir, t0)
  local col, rows = csv(dir .. "/contacts.csv")
  local weight = 58.0 * 9.81
  local seen = checks.cones(col, rows, weight, function(t) return t >= t0 - 1e-9 end)
  seen.slip, seen.rows, seen.sole_ratio = 0, 0, 0
  local function corner_force(r, k, i) return r[col[string.format("robot.point_forces[%d]", 3 * k + i)]] end
  for _, r in ipairs(rows) do
    if r[col.time] >= t0 - 1e-9 then
      seen.rows = seen.rows + 1
      for s, f in ipairs{"r_sole", "l_sole"} do
        local dx, dy = r[col["slip_" .. f .. ".error[0]"]], r[col["slip_" .. f .. ".error[1]"]]
        seen.slip = math.max(seen.slip, math.sqrt(dx * dx + dy * dy))
        local fx, fy, fz = 0, 0, 0
        for k = 4 * (s - 1), 4 * s - 1 do fx, fy, fz = fx + corner_force(r, k, 0), fy + corner_force(r, k, 1), fz + corner_force(r, k, 2) end
        seen.sole_ratio = math.max(seen.sole_ratio, math.sqrt(fx * fx + fy * fy) / fz)
      end
    end
  end
  return seen
end

-- the new default: no option at all
local new_dir, new_ok = balance("default", 1.5, "")
check(new_ok, "balance.lua (default stage) at " .. force .. " N ran to its end: it stands, its CoM came back (" ..
              new_dir .. ".log)")
local t_new = push_onset(new_dir)
local new = contacts(new_dir, t_new)
check(new.rows > 1000, string.format("default: %d contact rows from the push's onset (1 ms each)", new.rows))
check(new.loaded == 2 * new.rows, string.format("default: both soles loaded in every row (%d of %d)", new.loaded,
                                                2 * new.rows))
check(new.tipped == 0, string.format("default: no corner off the ground from the push on (%d sole rows with one off)",
                                     new.tipped))
check(new.sole_ratio < mu_stage, string.format("default: each sole's resultant inside the stage's cone, largest " ..
                                               "|f_t|/f_z %.3f < %.1f", new.sole_ratio, mu_stage))
print(string.format("     (a corner's own largest |f_t|/f_n, over corners above 5 N: %.3f; the floor's mu 0.8)", new.ratio))
check(new.margin > 0, string.format("default: each sole's CoP inside its rectangle, least margin %.1f mm", 1e3 * new.margin))
check(new.slip < 1e-3, string.format("default: no sole slipped, largest displacement %.3f mm < 1 mm", 1e3 * new.slip))

-- the old default: the equality-only stage tips (1 s: it lifts a corner ~50 ms into the push)
local old_dir = balance("equality", 1.0, "stage=equality")
local t_old = push_onset(old_dir)
check(math.abs(t_old - t_new) < 1e-9, string.format("both runs pushed at the same time (%.4f s, %.4f s)", t_new, t_old))
local old = contacts(old_dir, t_old)
check(old.tipped > 0, string.format("stage=equality tips under the same push: a corner off in %d sole rows", old.tipped))
finish()
