-- SotTorqueSolver's constrained mode from Lua (docs/hqp.md sec. 6), as a user sets it up:
-- HRP-2 on both soles (wrench cones from friction and the sole rectangle, the soles'
-- placements plugged), CoM, chest and posture tasks, torque limits, a task given as
-- bounds. Checked in Lua against the physics, not against the solver: every sole's
-- friction and centre of pressure inside its bounds, the torques inside their limits, the
-- ground carrying the robot, a bounded task inside its bounds; diagnosis() names what is
-- active and the failing level; the equality mode is untouched and gives the same torque
-- when nothing binds. Run by ctest as: sotvsa tests/sot/test_sot_constrained_lua.lua
load_plugin("dynamics")
load_plugin("sot")

local robot = new("RobotDynamics", "robot", {urdf = "scripts/models/hrp2_vsa.urdf"})
for _, f in ipairs{"r_sole", "l_sole", "chest"} do robot:add_frame(f) end
local nv = robot:nv()
local na = nv - 6
local zeros = {}
for i = 1, nv do zeros[i] = 0 end
-- half-sitting (scripts/models/hrp2_vsa.urdf's posture): q = (x, y, z, qx, qy, qz, qw, joints)
local q = {}
for i = 1, nv + 1 do q[i] = 0 end
q[3], q[7] = 0.648702, 1
for _, side in ipairs{"r", "l"} do
  q[robot:idx_q(side .. "_hip_pitch") + 1] = -0.453786
  q[robot:idx_q(side .. "_knee") + 1] = 0.872665
  q[robot:idx_q(side .. "_ankle_pitch") + 1] = -0.418879
end
robot.q = q
robot.v = zeros
local S = {}
for i = 1, na do
  S[i] = {}
  for j = 1, nv do S[i][j] = (j == i + 6) and 1 or 0 end
end

local function expect_error(fn, words, what)
  local ok, err = pcall(fn)
  assert(not ok, what .. ": no error")
  assert(tostring(err):find(words, 1, true), what .. ": the message does not say '" .. words .. "': " .. tostring(err))
end

-- A solver on the robot: constrained or not; `inequality` adds a bounded task above the posture.
local function build(name, constrained, inequality)
  local sot = new("SotTorqueSolver", name, {nv = nv, constrained = constrained, metric = "moore_penrose"})
  plug(robot.M, sot.M)
  plug(robot.b, sot.b)
  for _, f in ipairs{"r_sole", "l_sole"} do
    sot:add_contact(f, 6)
    plug(robot[f .. "_J"], sot[f .. "_J"])
    plug(robot[f .. "_dJv"], sot[f .. "_drift"])
    if constrained then plug(robot[f .. "_placement"], sot[f .. "_placement"]) end
  end
  sot:add_task("com", 3)
  plug(robot.Jcom, sot.com_J)
  plug(robot.com_drift, sot.com_drift)
  sot:add_task("chest", 3)
  local J = robot.chest_J(0)
  sot.chest_J = {J[4], J[5], J[6]}  -- angular rows: hold the chest's orientation
  if inequality then
    sot:add_inequality("knee", 1)
    local row = {}
    for j = 1, nv do row[j] = (j == robot:idx_v("r_knee") + 1) and 1 or 0 end  -- r_knee's acceleration
    sot.knee_J = {row}
  end
  sot:add_task("posture", na)
  sot.posture_J = S
  sot.posture_ddx_ref = (function() local r = {} for i = 1, na do r[i] = (i % 3 == 0) and 3 or -2 end return r end)()
  return sot
end

local sot = build("sot", true, true)
assert(sot:tasks() == "com chest knee posture", "tasks in priority order: " .. sot:tasks())
sot.friction = 0.3
sot.sole_length, sot.sole_width, sot.sole_center_x = 0.23, 0.136, 0.015

-- what the physics says every answer must satisfy
local function check_physics(s, what, tau_limit)
  local f = s.f(0)
  local fz = 0
  for k = 0, 1 do
    local fx, fy, z, nx, ny = f[6 * k + 1], f[6 * k + 2], f[6 * k + 3], f[6 * k + 4], f[6 * k + 5]
    fz = fz + z
    local tol = 1e-6 * (1 + z)
    assert(z > -tol, what .. ": a sole pulls, f_z = " .. z)
    assert(math.abs(fx) <= s.friction * z + tol and math.abs(fy) <= s.friction * z + tol,
           string.format("%s: sole %d slips: f = (%g, %g, %g)", what, k + 1, fx, fy, z))
    if z > 1 then  -- the centre of pressure in the sole frame (flat on the ground: world axes)
      local px, py = -ny / z, nx / z
      assert(math.abs(px - s.sole_center_x) <= 0.5 * s.sole_length + 1e-6 and math.abs(py) <= 0.5 * s.sole_width + 1e-6,
             string.format("%s: sole %d's CoP (%.4f, %.4f) m is outside it", what, k + 1, px, py))
    end
  end
  if tau_limit then
    local tau = s.tau(0)
    for j = 1, na do assert(math.abs(tau[j]) <= tau_limit[j] + 1e-6, what .. ": tau[" .. j .. "] = " .. tau[j]) end
  end
  return fz
end

-- 1. standing, nothing asked: optimal, the ground carries the robot
sot.com_ddx_ref = {0, 0, 0}
assert(not sot.fault(0) and sot.status(0) == 0, "standing: " .. sot:diagnosis())
local m = robot:mass()
local fz = check_physics(sot, "standing")
assert(math.abs(fz - m * 9.81) < 1e-3 * m * 9.81, "standing: the feet carry " .. fz .. " N, not m g")

-- 2. a sideways CoM acceleration beyond friction: the friction bound holds and is named
sot.com_ddx_ref = {0, 4, 0}  -- 58 kg x 4 m/s^2 > 0.3 m g
assert(sot.status(0) == 0, "sideways: " .. sot:diagnosis())
assert(sot.active_constraints(0) > 0, "sideways: nothing active")
check_physics(sot, "sideways")
assert(sot.com_residual(0) > 0.1, "sideways: the CoM task should give way, residual " .. sot.com_residual(0))
assert(sot:diagnosis():find("friction_y", 1, true), "sideways: diagnosis does not name the friction: " .. sot:diagnosis())

-- 3. the bounded task: the knee's acceleration kept in [0.5, 1] rad/s^2 (the posture
-- below asks -2 of it)
sot.com_ddx_ref = {0, 0, 0}
sot.knee_lower, sot.knee_upper = {0.5}, {1}
local qdd = sot.qdd(0)
local knee = robot:idx_v("r_knee") + 1
assert(qdd[knee] >= 0.5 - 1e-8 and qdd[knee] <= 1 + 1e-8, "knee acceleration " .. qdd[knee] .. " outside its bounds")
assert(sot.knee_residual(0) < 1e-9, "knee bound violated by " .. sot.knee_residual(0))
assert(sot:diagnosis():find("knee[1] at lower", 1, true), "diagnosis does not name the knee bound: " .. sot:diagnosis())

-- 4. torque limits that bind (70 % of the free torques, >= 5 N m)
sot.knee_lower, sot.knee_upper = {-1e9}, {1e9}  -- opened far away (see test_constrained_id)
local free_tau = sot.tau(0)
local limit = {}
for j = 1, na do limit[j] = math.max(5, 0.7 * math.abs(free_tau[j])) end
sot.torque_limit = limit
assert(sot.status(0) == 0, "torque limits: " .. sot:diagnosis())
check_physics(sot, "torque limits", limit)
assert(sot:diagnosis():find("limit", 1, true), "diagnosis does not name a torque at its limit: " .. sot:diagnosis())

-- 5. infeasible: 400 N on each sole with 1 N m per joint
local one = {}
for j = 1, na do one[j] = 1 end
sot.torque_limit = one
sot.min_normal_force = 400
assert(sot.status(0) == 1 and not sot.fault(0), "infeasible: status " .. sot.status(0) .. ", " .. sot:diagnosis())
assert(sot:diagnosis():find("failing level: the wrench cones and torque limits", 1, true), sot:diagnosis())
for _, x in ipairs(sot.tau(0)) do assert(x == x and math.abs(x) < 1e6, "infeasible: a non-finite torque") end
sot.min_normal_force = 0
sot.torque_limit = {}
assert(sot.status(0) == 0, "back to feasible: " .. sot:diagnosis())

-- 6. nothing binding: the same torque as the equality-only solver
local eq = build("sot_eq", false, false)
local c = build("sot_c", true, false)
c.friction = 1.0
eq.com_ddx_ref, c.com_ddx_ref = {0.1, 0, 0.3}, {0.1, 0, 0.3}
assert(c.active_constraints(0) == 0, "nothing should bind: " .. c:diagnosis())
local t1, t2 = eq.tau(0), c.tau(0)
local d, n = 0, 0
for j = 1, na do
  d = math.max(d, math.abs(t1[j] - t2[j]))
  n = math.max(n, math.abs(t1[j]))
end
assert(d < 1e-8 * (1 + n), "constrained and equality-only torques differ by " .. d .. " N m")
assert(c:diagnosis() == "optimal; active constraints: none", c:diagnosis())

-- 6b. the diamond CoP region with a corner floor: a forward CoM acceleration that puts the
-- rectangle's CoPs on the front edges; every corner of a rigid foot on 4 springs,
-- f_z/4 (1 +- p_x/X +- p_y/Y) (docs/hqp.md sec. 6.13), keeps >= 20 N
sot.com_ddx_ref = {2, 0, 0}
local function least_corner(s)
  local f, least = s.f(0), math.huge
  local X, Y = 0.5 * s.sole_length, 0.5 * s.sole_width
  for k = 0, 1 do
    local z, nx, ny = f[6 * k + 3], f[6 * k + 4], f[6 * k + 5]
    local px, py = -ny / z - s.sole_center_x, nx / z  -- about the rectangle's centre (flat soles: world axes)
    for _, sx in ipairs{-1, 1} do
      for _, sy in ipairs{-1, 1} do least = math.min(least, z / 4 * (1 + sx * px / X + sy * py / Y)) end
    end
  end
  return least
end
local rect_least = least_corner(sot)
sot.cop_region = "diamond"
sot.min_corner_force = 20
assert(sot.status(0) == 0, "diamond: " .. sot:diagnosis())
check_physics(sot, "diamond")
local diamond_least = least_corner(sot)
assert(rect_least < 20 and diamond_least > 20 - 1e-6,
       string.format("the diamond's least corner force %.3f N (rectangle %.3f N), expected >= 20", diamond_least, rect_least))
assert(sot:diagnosis():find("corner_", 1, true), "diagnosis does not name a corner row: " .. sot:diagnosis())
sot.cop_region, sot.min_corner_force = "rectangle", 0
sot.com_ddx_ref = {0, 0, 0}

-- 7. errors that say what to do
expect_error(function() eq:add_inequality("x", 1) end, "needs the constrained mode", "add_inequality on the equality solver")
local plain = new("SotTorqueSolver", "plain", {nv = nv})
plain:add_contact("foot", 12)
expect_error(function() plain.constrained = true end, "cannot change once contacts", "constrained after a contact")
local c2 = new("SotTorqueSolver", "c2", {nv = nv, constrained = true})
expect_error(function() c2:add_contact("foot", 12) end, "needs 6-row soles", "a 12-row contact")
expect_error(function() c2.torque_limit = {1, 2, 3} end, "expected na = 30", "torque_limit of the wrong size")
expect_error(function() c2.friction = -1 end, "friction must be", "a negative friction")
expect_error(function() c2.cop_region = "circle" end, "cop_region must be \"rectangle\" or \"diamond\"", "an unknown region")
expect_error(function() c2.min_corner_force = -1 end, "min_corner_force must be", "a negative corner floor")
expect_error(function() c2.moment_weight = -1 end, "moment_weight must be", "a negative moment weight")
expect_error(function() c2.regularisation = "moments" end, "torque_and_moments", "an unknown regularisation")
-- the torque-rate level (docs/hqp.md sec. 6.14): on by default, set from Lua, its errors
assert(c2.torque_rate[1] == 9400 and #c2.torque_rate == 1, "torque_rate's default is not {9400}")
c2.torque_rate = {}
assert(#c2.torque_rate == 0, "torque_rate = {} (off) was not taken")
c2.torque_rate = {3000}
c2.torque_rate_trigger = "always"
assert(c2.torque_rate_trigger == "always", "torque_rate_trigger was not taken")
expect_error(function() c2.torque_rate = {1, 2} end, "expected 1 or na = 30", "torque_rate of the wrong size")
expect_error(function() c2.torque_rate = {-1} end, "torque_rate[1] must be > 0", "a negative torque rate")
expect_error(function() c2.torque_rate_trigger = "never" end, "on_change", "an unknown trigger")
c2.regularisation = "torque_and_moments"
assert(c2.regularisation == "torque_and_moments", "the regularisation was not taken")
expect_error(function() sot.regularisation = "torque_and_moments" end, "cannot change once tasks exist",
             "the regularisation with tasks")

-- it runs: a few ticks
sink(sot.tau)
run{ticks = 10}
print(string.format("constrained sot from Lua: f_z %.1f N standing; knee bound, friction, torque limits and the " ..
                    "infeasible case as asked; equality-only torques equal to %.1e N m; diamond: least corner " ..
                    "%.1f N (rectangle %.1f N)", fz, d, diamond_least, rect_least))
