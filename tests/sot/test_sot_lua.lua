-- The whole-body torque stage assembled from Lua, as a user would: RobotDynamics on the
-- HRP-2-sized model, SotTorqueSolver with both soles as supports, a CoM task, a chest
-- orientation task through a TaskFeature and a posture task. The predicted motion must
-- meet the CoM reference, keep the soles still, and its ground reactions must carry
-- m (g + c_z_dd) (the C++ tests check the same against an independent forward dynamics).
-- Run by ctest as: sotvsa tests/sot/test_sot_lua.lua (from the source root).
load_plugin("dynamics")
load_plugin("sot")

local robot = new("RobotDynamics", "robot", {urdf = "scripts/models/hrp2_vsa.urdf"})
for _, f in ipairs{"r_sole", "l_sole", "chest"} do robot:add_frame(f) end
local nv = robot:nv()
local na = nv - 6

local sot = new("SotTorqueSolver", "sot", {nv = nv, metric = "support_consistent"})
plug(robot.M, sot.M)
plug(robot.b, sot.b)
for _, f in ipairs{"r_sole", "l_sole"} do
  sot:add_contact(f, 6)
  plug(robot[f .. "_J"], sot[f .. "_J"])
  plug(robot[f .. "_dJv"], sot[f .. "_drift"])
end

sot:add_task("com", 3)
plug(robot.Jcom, sot.com_J)
plug(robot.com_drift, sot.com_drift)
local com_dd = {0.2, -0.1, 0.5}
sot.com_ddx_ref = com_dd

local zeros = {}
for i = 1, nv do zeros[i] = 0 end
local chest = new("TaskFeature", "chest", {kind = "orientation", kp = 100, kd = 20})
plug(robot.chest_J, chest.J)
plug(robot.chest_dJv, chest.drift)
plug(robot.chest_placement, chest.placement)
chest.dq = zeros
local c, s = math.cos(0.05), math.sin(0.05)  -- lean the chest 0.05 rad about y
chest.placement_ref = {{c, 0, s, 0}, {0, 1, 0, 0}, {-s, 0, c, 0}, {0, 0, 0, 1}}
sot:add_task("chest", 3)
plug(chest.task_J, sot.chest_J)
plug(chest.task_drift, sot.chest_drift)
plug(chest.ddx_ref, sot.chest_ddx_ref)

sot:add_task("posture", na)
local S = {}
for i = 1, na do
  S[i] = {}
  for j = 1, nv do S[i][j] = (j == i + 6) and 1 or 0 end
end
sot.posture_J = S
sot.posture_damping = 0.01
assert(sot:tasks() == "com chest posture", "tasks in priority order: " .. sot:tasks())

local function matvec(M, x)
  local y = {}
  for i = 1, #M do
    local acc = 0
    for j = 1, #x do acc = acc + M[i][j] * x[j] end
    y[i] = acc
  end
  return y
end

local tau, qdd, f = sot.tau(0), sot.qdd(0), sot.f(0)
assert(#tau == na and #qdd == nv and #f == 12, "sizes: tau " .. #tau .. ", qdd " .. #qdd .. ", f " .. #f)
assert(not sot.fault(0), "the solve failed")
-- the CoM acceleration of the predicted motion is the reference
local ddc = matvec(robot.Jcom(0), qdd)
local drift = robot.com_drift(0)
for i = 1, 3 do
  local e = math.abs(ddc[i] + drift[i] - com_dd[i])
  assert(e < 1e-8, "CoM acceleration " .. i .. " off by " .. e)
end
-- the soles do not accelerate
for _, name in ipairs{"r_sole", "l_sole"} do
  local a = matvec(robot[name .. "_J"](0), qdd)
  local d = robot[name .. "_dJv"](0)
  for i = 1, 6 do assert(math.abs(a[i] + d[i]) < 1e-8, name .. " accelerates: " .. (a[i] + d[i])) end
end
-- the ground carries the robot: f_z of both soles = m (g + c_z_dd)
local m = robot:mass()
local fz = f[3] + f[9]
assert(math.abs(fz - m * (9.81 + com_dd[3])) < 1e-6 * m * 9.81, "vertical reaction " .. fz .. " N")
assert(f[3] > 0 and f[9] > 0, "both feet push on the ground")
assert(sot.chest_residual(0) < 1e-8, "chest task not met: " .. sot.chest_residual(0))

-- it runs: a sink and a few ticks
sink(sot.tau)
run{ticks = 10}
print(string.format("sot from Lua: |tau| ok, f_z = %.1f + %.1f N = m (g + %.2f), posture residual %.3f",
                    f[3], f[9], com_dd[3], sot.posture_residual(0)))
