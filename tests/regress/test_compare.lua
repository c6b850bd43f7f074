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

if failures > 0 then error(failures .. " comparison checks failed", 0) end
print("all comparison checks pass")
