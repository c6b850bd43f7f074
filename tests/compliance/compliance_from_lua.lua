-- The README's use of the ComplianceSolver from the shell: HRP-2 on its right foot, the
-- paper's foot reference (as a vech) for the left sole; K must be inside [K_min, K_max].
load_plugin("dynamics"); load_plugin("compliance")
robot = new("RobotDynamics", "robot", {urdf = "scripts/models/hrp2_vsa.urdf"})
robot:add_frame("r_sole"); robot:add_frame("l_sole")
c = new("ComplianceSolver", "compliance", {na = 30, ns = 6, K_min = 20, K_max = 2e4})
c:add_task("foot", 6)
plug(robot.r_sole_J, c.support_J)
plug(robot.l_sole_J, c.foot_J)
c.foot_gamma_ref = {0, 0, 5e-4, 0, 0, 0, 0, 0, 0, 2.5e-5, 0, 0, 0, 0, 0, 2.5e-5, 0, 0, 0, 0, 0}
local K = c.K(0)
assert(#K == 30, "K has na entries")
for j = 1, #K do
  assert(K[j] >= 20 * (1 - 1e-12) and K[j] <= 2e4 * (1 + 1e-12), "K[" .. j .. "] = " .. K[j] .. " is outside [20, 2e4]")
end
assert(c.fault(0) == false, "no fault")
assert(c:diagnosis() == "ok", c:diagnosis())
local ok = pcall(function() c.foot_gamma_ref = {1, 2, 3} end)
assert(not ok or not pcall(function() return c.K(1) end), "a reference of the wrong size is refused")
print("compliance from Lua: ok")
