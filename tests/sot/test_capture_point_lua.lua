-- The capture-point CoM law from the shell, as push_sweep.lua and capture_point.lua use it:
-- CapturePointCom's acceleration against the law written out in Lua (inside the support,
-- clamped onto its edge, with an angular-momentum rate), its push_bound against the LIP's
-- closed form, and its errors. Run by ctest as: sotvsa tests/sot/test_capture_point_lua.lua
-- (from the source root).
load_plugin("sot")

local function expect_error(fn, words, what)
  local ok, err = pcall(fn)
  assert(not ok, what .. ": no error")
  assert(tostring(err):find(words, 1, true), what .. ": the message does not say '" .. words .. "': " .. tostring(err))
end
local function near(a, b, tol, what)
  assert(math.abs(a - b) <= tol, string.format("%s: %.15g, expected %.15g", what, a, b))
end

local z, g, k, m = 0.817, 9.81, 10, 58
local box = {-0.07, 0.12, -0.09, 0.09}
local cp = new("CapturePointCom", "cp", {com_height = z, gain = k, support = box})
local nv = 4
local J = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}  -- c' = the first three velocities
cp.J = J
local c_ref = {0.02, 0.0, z}
cp.com_ref = c_ref
local w = math.sqrt(g / z)

-- the law written out: p* = xi + k/w (xi - xi_ref), clamped; c'' = w^2 (c - p) (+ L' term)
local function expected(c, v, L_dot, mass)
  local out = {}
  for i = 1, 2 do
    local xi = c[i] + v[i] / w
    local p = math.min(math.max(xi + k / w * (xi - c_ref[i]), box[2 * i - 1]), box[2 * i])
    out[i] = w * w * (c[i] - p)
  end
  if mass > 0 then
    out[1] = out[1] - L_dot[2] * w * w / (mass * g)
    out[2] = out[2] + L_dot[1] * w * w / (mass * g)
  end
  out[3] = 100 * (c_ref[3] - c[3]) - 20 * v[3]
  return out
end

local cases = {
  {c = {0.02, 0.005, z - 0.001}, v = {0.01, 0.02, 0.003, 0}},  -- inside
  {c = {0.02, 0.01, z}, v = {0.0, 0.3, 0.0, 0}},               -- pushed along +y: clamped
  {c = {0.0, -0.01, z}, v = {-0.4, -0.3, 0.0, 0}},             -- both axes clamped
}
local t = 0
for _, case in ipairs(cases) do
  for _, mass in ipairs{0, m} do
    cp.com = case.c
    cp.dq = case.v
    cp.mass = mass
    local L_dot = {3.0, -2.0, 0.5}
    cp.angular_momentum_rate = L_dot
    local got, want = cp.ddx_ref(t), expected(case.c, case.v, L_dot, mass)
    for i = 1, 3 do near(got[i], want[i], 1e-12, string.format("ddx_ref[%d] (mass %g)", i, mass)) end
  end
end
assert(cp.saturated(t) == true, "the last case was clamped")

-- the LIP's bound: m g d / (z (1 - e^{-w T}))
near(cp:push_bound(m, 0.128, 0.1), m * g * 0.128 / (z * (1 - math.exp(-w * 0.1))), 1e-9, "push_bound")
near(cp:push_bound(m, 0.128, 0.1), 304.4, 0.1, "push_bound on balance.lua's stance")

expect_error(function() cp.support = {0.1, 0.0, -0.1, 0.1} end, "min <= max", "an empty support box")
expect_error(function() cp.gain = 0 end, "gain is 0", "a zero gain")
expect_error(function() cp:push_bound(0, 0.1, 0.1) end, "mass must be positive", "a zero mass")
cp.angular_momentum_rate = {1, 2}
expect_error(function() cp.ddx_ref(t) end, "has 2 rows, expected 3", "a 2-row angular momentum rate")
print(string.format("CapturePointCom from Lua: the law as written out, push_bound %.1f N", cp:push_bound(m, 0.128, 0.1)))
