-- What the scenario tests that run a whole-body script share (test_jump_takeoff.lua,
-- test_jump_landing.lua, test_balance_default_push.lua, test_capture_point_reach.lua): the
-- script's run, the traces' readers, the pass/fail tally and the simulator's ground forces
-- against the floor's cone.
local checks = {}
local os_util = dofile("scripts/os_util.lua")

-- checks.run(sotvsa, script, dir, options) -> true if `sotvsa <script> <dir> <options>`
-- (options: words separated by spaces) exited 0, else false and how it ended; run from the
-- checkout's root, every word quoted, its output into <dir>.log. What an earlier run left
-- in <dir> and <dir>.log is removed first, so that a run that dies early is not graded on
-- its predecessor's files.
function checks.run(sotvsa, script, dir, options)
  os_util.mkdir(dir:match("^(.*)/[^/]+$") or ".")
  os_util.run({"rm", "-rf", dir, dir .. ".log"}, "")
  local words = {sotvsa, script, dir}
  for w in options:gmatch("%S+") do words[#words + 1] = w end
  return os_util.run(words, " > " .. os_util.quote(dir .. ".log") .. " 2>&1")
end

-- The traces and figures, read by the project's own readers (the regression runs').
local compare = dofile("scripts/regress/compare.lua")
local figures = dofile("scripts/metrics.lua")
-- checks.csv(path) -> the columns' indices by name, the rows
function checks.csv(path)
  local t = assert(compare.read_csv(path))
  return t.index, t.rows
end
-- checks.metrics(dir) -> jump.lua's figures in dir/jump.metrics.csv by name
function checks.metrics(dir)
  local _, by_name = assert(figures.read(dir .. "/jump.metrics.csv"))
  local m = {}
  for name, e in pairs(by_name) do m[name] = e.value end
  return m
end

-- A tally: checks.tally() -> check(ok, text), finish() (prints the count, exits non-zero on a failure).
function checks.tally()
  local passed, failures = 0, 0
  local function check(ok, text)
    print((ok and "ok   " or "FAIL ") .. text)
    if ok then passed = passed + 1 else failures = failures + 1 end
  end
  local function finish()
    print(string.format("%d passed, %d failed", passed, failures))
    os.exit(failures == 0 and 0 or 1)
  end
  return check, finish
end

-- The simulator's ground forces (its corners' point_forces and contacts at 10 kHz,
-- jump_force.csv's columns `col`, rows `rows`) on every sole carrying more than 2 % of
-- `weight` [N], at the rows whose time `counted(t)` accepts: every corner above 5 N inside
-- the floor's friction cone (|f_t| / f_n, not slipping), every corner of the sole down, and
-- its CoP (from the corners' normal forces at their places, HRP-2's sole: x 0.13 / -0.10 m,
-- y +-0.068 m about the ankle) inside the sole's rectangle.
-- Returns {ratio = the largest corner |f_t| / f_n, margin = the least CoP distance to an
-- edge [m], tipped = loaded samples with a corner off, loaded = loaded sole samples}.
function checks.cones(col, rows, weight, counted)
  local cx, cy = {0.13, 0.13, -0.1, -0.1}, {0.068, -0.068, 0.068, -0.068}
  local seen = {ratio = 0, margin = math.huge, tipped = 0, loaded = 0}
  for _, r in ipairs(rows) do
    if counted(r[col.time]) then
      for s = 0, 1 do
        local fz, mx, my, ratio, down = 0, 0, 0, 0, true
        for c = 1, 4 do
          local k = 4 * s + c - 1
          local fx = r[col[string.format("robot.point_forces[%d]", 3 * k)]]
          local fy = r[col[string.format("robot.point_forces[%d]", 3 * k + 1)]]
          local fn = r[col[string.format("robot.point_forces[%d]", 3 * k + 2)]]
          fz, mx, my = fz + fn, mx + fn * cx[c], my + fn * cy[c]
          if fn > 5 then ratio = math.max(ratio, math.sqrt(fx * fx + fy * fy) / fn) end
          down = down and r[col["robot.contacts[" .. k .. "]"]] ~= 0
        end
        if fz > 0.02 * weight then
          seen.loaded = seen.loaded + 1
          seen.ratio = math.max(seen.ratio, ratio)
          seen.margin = math.min(seen.margin, 0.115 - math.abs(mx / fz - 0.015), 0.068 - math.abs(my / fz))
          if not down then seen.tipped = seen.tipped + 1 end
        end
      end
    end
  end
  return seen
end

return checks
