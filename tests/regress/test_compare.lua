-- The regression runs' comparisons (scripts/regress/compare.lua) on cases whose answer
-- is known by construction: a step moved by one tick, a trace scaled by 20 %, metrics
-- at and past their bounds.
--   sotvsa tests/regress/test_compare.lua <scratch_dir>
local compare = dofile("scripts/regress/compare.lua")
local metrics = dofile("scripts/metrics.lua")
local dir = assert(arg and arg[1], "give a scratch directory")
os.execute("mkdir -p '" .. dir .. "'")

local failures = 0
local function check(cond, what)
  if not cond then
    failures = failures + 1
    print("FAIL: " .. what)
  else
    print("ok:   " .. what)
  end
end

-- Metrics: |now - golden| <= abs + rel |golden|.
local rule = {abs = 0.1, rel = 0.01}
check(compare.metric(100, 101.0, rule), "a metric 1 % + 0.1 off is within abs 0.1 + rel 1 %")
check(not compare.metric(100, 101.2, rule), "a metric 1.2 % off is not")
check(not compare.metric(10, 12, rule), "a metric 20 % off fails")
check(compare.metric(nil, nil, rule), "a figure absent in both runs passes")
check(not compare.metric(nil, 3, rule), "a figure that appears fails")
check(not compare.metric(3, nil, rule), "a figure that disappears fails")
check(compare.metric(0 / 0, 0 / 0, rule), "NaN in both passes")
check(not compare.metric(1, 0 / 0, rule), "NaN where the golden has a number fails")
check(compare.metric(5, 5, {abs = 0, rel = 0}), "equal values pass a zero tolerance")
check(not compare.metric(5, 5 + 1e-15, {abs = 0, rel = 0}), "one ulp fails a zero tolerance")

-- Rules: the first matching pattern decides, anchored at both ends.
local rules = {default = {abs = 1}, {"awas%..*", abs = 2}, {".*_ms", abs = 3}}
check(compare.rule_for(rules, "awas.rise_ms").abs == 2, "the first matching pattern wins")
check(compare.rule_for(rules, "maccepa.rise_ms").abs == 3, "a later pattern matches when the first does not")
check(compare.rule_for(rules, "x_awas.rms").abs == 1, "patterns are anchored: no match falls to the default")

-- Metrics files round-trip every digit, nan, inf and an absent figure.
local m = metrics.new(dir, "roundtrip")
m:result("third", 1 / 3, "", "")
m:result("nan", 0 / 0)
m:result("inf", math.huge)
m:result("absent", nil)
m:timing("t", 12.5)
m:write()
local _, by = metrics.read(dir .. "/roundtrip.metrics.csv")
check(by.third.value == 1 / 3, "1/3 comes back to the bit")
check(by.nan.value ~= by.nan.value, "nan comes back as NaN")
check(by.inf.value == math.huge, "inf comes back")
check(by.absent.value == nil, "an absent figure comes back absent")
check(by.t.kind == "timing", "the kind is kept")
check(not pcall(m.result, m, "third", 1), "a figure recorded twice is an error")
check(not pcall(m.result, m, "bad name", 1), "a name with a space is refused")

-- A trace with a unit step at `at` (every tick a row, as a 10 kHz tracer writes).
local function step_trace(name, at, scale)
  local path = dir .. "/" .. name .. ".csv"
  local f = assert(io.open(path, "w"))
  f:write("tick,time,s[0]\n")
  for k = 0, 400 do f:write(string.format("%d,%.17g,%.17g\n", k, k * 1e-4, (k >= at and 1 or 0) * (scale or 1))) end
  f:close()
  return assert(compare.read_csv(path))
end
-- The golden's step at tick 204, just before a grid point (every 5: 200, 205): the
-- grid sees a shift when it moves the step across a grid point by more than the warp.
local golden_trace = step_trace("golden", 204)
local tube1 = compare.tube(golden_trace, "s[0]", 5, 1)
local tube0 = compare.tube(golden_trace, "s[0]", 5, 0)
check(#tube1.ticks == 81, "a tube every 5 ticks over 0..400 has 81 points")
local tol = {abs = 1e-9, rel = 0.01}
check(compare.signal(tube1, golden_trace, "s[0]", {abs = 0, rel = 0}).passed, "the golden's own trace passes at zero tolerance")
local later1 = step_trace("later1", 205)
local later2 = step_trace("later2", 206)
local earlier1 = step_trace("earlier1", 203)
check(compare.signal(tube1, later1, "s[0]", tol).passed, "a step one tick later passes with warp 1")
check(compare.signal(tube1, earlier1, "s[0]", tol).passed, "a step one tick earlier passes with warp 1")
check(not compare.signal(tube1, later2, "s[0]", tol).passed, "a step two ticks later fails with warp 1")
local on_grid = step_trace("on_grid", 205)
check(compare.signal(compare.tube(on_grid, "s[0]", 5, 1), later2, "s[0]", tol).passed,
      "a step on a grid point, one tick later, passes with warp 1")
check(not compare.signal(compare.tube(on_grid, "s[0]", 5, 0), later2, "s[0]", tol).passed,
      "the same fails with warp 0")
check(compare.signal(tube0, golden_trace, "s[0]", {abs = 0, rel = 0}).passed, "warp 0: the golden's own trace passes")
local r = compare.signal(tube1, step_trace("scaled", 204, 1.2), "s[0]", tol)
check(not r.passed and math.abs(r.worst - 0.2) < 1e-12, "a trace 20 % larger fails, 0.2 outside its tube")
check(compare.signal(tube1, step_trace("scaled_small", 204, 1.005), "s[0]", tol).passed,
      "a trace 0.5 % larger passes 1 % of its scale")
-- A shorter run: the golden's later samples are missing.
local f = assert(io.open(dir .. "/short.csv", "w"))
f:write("tick,time,s[0]\n")
for k = 0, 300 do f:write(string.format("%d,%.17g,%d\n", k, k * 1e-4, k >= 204 and 1 or 0)) end
f:close()
local short = compare.signal(tube1, assert(compare.read_csv(dir .. "/short.csv")), "s[0]", tol)
check(not short.passed and short.missing == 20, "a run shorter than the golden fails, 20 samples missing")
check(not compare.signal(tube1, golden_trace, "t[0]", tol).passed, "a column the run lacks fails")

-- Between grid points: a one-tick spike off the grid fails (the cell tube sees every
-- row), NaN in the run fails, a run longer than the golden fails.
local function edited(name, fn)
  local path = dir .. "/" .. name .. ".csv"
  local out = assert(io.open(path, "w"))
  out:write("tick,time,s[0]\n")
  for k = 0, 400 do out:write(string.format("%d,%.17g,%s\n", k, k * 1e-4, fn(k))) end
  out:close()
  return assert(compare.read_csv(path))
end
local spike = edited("spike", function(k) return k == 302 and "1.5" or (k >= 204 and "1" or "0") end)
check(not compare.signal(tube1, spike, "s[0]", tol).passed, "a spike between grid points fails")
local nan_run = edited("nan_run", function(k) return k == 302 and "nan" or (k >= 204 and "1" or "0") end)
local r_nan = compare.signal(tube1, nan_run, "s[0]", tol)
check(not r_nan.passed and r_nan.error and r_nan.error:find("NaN"), "a NaN in the run fails, and says so")
do
  local path = dir .. "/longer.csv"
  local out = assert(io.open(path, "w"))
  out:write("tick,time,s[0]\n")
  for k = 0, 450 do out:write(string.format("%d,%.17g,%d\n", k, k * 1e-4, k >= 204 and 1 or 0)) end
  out:close()
  local r_long = compare.signal(tube1, assert(compare.read_csv(path)), "s[0]", tol)
  check(not r_long.passed and r_long.beyond == 46, "a run longer than the golden fails (46 rows past its last cell)")
end
do  -- rows at ticks 1, 11, 21, ...: none on a grid of every 10
  local path = dir .. "/off_grid.csv"
  local out = assert(io.open(path, "w"))
  out:write("tick,time,s[0]\n")
  for k = 1, 401, 10 do out:write(string.format("%d,%.17g,%d\n", k, k * 1e-4, 0)) end
  out:close()
  local tube, why = compare.tube(assert(compare.read_csv(path)), "s[0]", 10, 0)
  check(tube == nil and why:find("no row falls on the grid"), "a grid with no row on it is refused")
end
do  -- rows every 10 ticks: a grid of every 15 is not a multiple
  local path = dir .. "/decimated.csv"
  local out = assert(io.open(path, "w"))
  out:write("tick,time,s[0]\n")
  for k = 0, 400, 10 do out:write(string.format("%d,%.17g,%d\n", k, k * 1e-4, 0)) end
  out:close()
  local t = assert(compare.read_csv(path))
  local tube, why = compare.tube(t, "s[0]", 15, 0)
  check(tube == nil and why:find("multiple"), "a grid that is not a multiple of the row spacing is refused")
end

-- The scale: a signal's range, but at least 1e-3 of its magnitude.
local offset = edited("offset", function(k) return string.format("%.17g", 0.8 + (k >= 204 and 7e-6 or 0)) end)
local offset_tube = compare.tube(offset, "s[0]", 5, 1)
check(math.abs(compare.scale(offset_tube) - 0.8e-3) < 1e-8, "a signal that hardly moves is scaled by 1e-3 of its size")
check(math.abs(compare.scale(tube1) - 1) < 1e-12, "a step from 0 to 1 is scaled by its range")
local function offset_by(name, step)
  return edited(name, function(k) return string.format("%.17g", 0.8 + (k >= 204 and step or 0)) end)
end
check(compare.signal(offset_tube, offset_by("half_um", 7.5e-6), "s[0]", {abs = 0, rel = 1e-3}).passed,
      "0.8 m moving 7.5 instead of 7 micrometres passes (0.8 micrometre tolerance)")
check(not compare.signal(offset_tube, offset_by("three_um", 10e-6), "s[0]", {abs = 0, rel = 1e-3}).passed,
      "moving 10 instead of 7 micrometres fails")

-- Infinities in figures must be equal.
check(not compare.metric(math.huge, 1e300, rule), "a finite value where the golden has inf fails")
check(not compare.metric(math.huge, -math.huge, rule), "-inf where the golden has inf fails")
check(compare.metric(math.huge, math.huge, rule), "inf against inf passes")

-- The golden's files, written and read back through golden.lua: the tube survives.
do
  local golden = dofile("scripts/regress/golden.lua")
  golden.root = dir .. "/goldens"
  local run_dir = dir .. "/run"
  os.execute("rm -rf '" .. golden.root .. "' && mkdir -p '" .. run_dir .. "'")
  os.execute("cp '" .. dir .. "/golden.csv' '" .. run_dir .. "/trace.csv'")
  local m2 = metrics.new(run_dir, "case")
  m2:result("x", 1.5, "", "a figure, with a comma")
  m2:timing("t_us", 3)
  m2:write()
  local scenario = {name = "case", command = {"none"}, metrics = "case.metrics.csv",
                    trace = {file = "trace.csv", every = 5, warp = 1, signals = {"s[0]"}}}
  check(golden.write(scenario, run_dir, {}) == "written", "a golden is written")
  check(golden.write(scenario, run_dir, {}) == "unchanged", "the same run again leaves it unchanged")
  local g = assert(golden.read(scenario))
  check(g.every == 5 and g.warp == 1, "the grid and warp come back from the provenance")
  local back = g.tubes["s[0]"]
  local same = #back.ticks == #tube1.ticks
  for k = 1, #tube1.ticks do
    for _, f in ipairs{"value", "lo", "hi", "cell_lo", "cell_hi"} do same = same and back[f][k] == tube1[f][k] end
  end
  check(same, "the tube read back equals the tube computed")
  check(compare.signal(back, later1, "s[0]", tol).passed and not compare.signal(back, later2, "s[0]", tol).passed,
        "and judges the shifted steps as before")
  local _, by_name = metrics.read(golden.dir("case") .. "/metrics.csv")
  check(by_name.x.description == "a figure; with a comma", "a description's comma does not shift the columns")
end

if failures > 0 then error(failures .. " comparison checks failed", 0) end
print("all comparison checks pass")
