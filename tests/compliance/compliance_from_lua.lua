-- The README's use of the ComplianceSolver from the shell: HRP-2 on its right foot, the
-- paper's foot reference for the left sole, as a matrix and as its vech (the same
-- solve); K must be inside [K_min, K_max].
load_plugin("dynamics"); load_plugin("compliance")
robot = new("RobotDynamics", "robot", {urdf = "scripts/models/hrp2_vsa.urdf"})
robot:add_frame("r_sole"); robot:add_frame("l_sole")
c = new("ComplianceSolver", "compliance", {na = 30, ns = 6, K_min = 20, K_max = 2e4})
c:add_task("foot", 6)
plug(robot.r_sole_J, c.support_J)
plug(robot.l_sole_J, c.foot_J)
-- compliance.md sec. 7's foot reference, diag(0, 0, 5e-4, 2.5e-5, 2.5e-5, 0), as a matrix.
local reference = {}
for i = 1, 6 do
  reference[i] = {}
  for j = 1, 6 do reference[i][j] = 0 end
end
reference[3][3], reference[4][4], reference[5][5] = 5e-4, 2.5e-5, 2.5e-5
c.foot_gamma_ref = reference
local from_matrix = c.foot_gamma(0)
-- The same as a vech (upper triangle column by column): (z, rx, ry) at positions 6, 10, 15.
c.foot_gamma_ref = {0, 0, 0, 0, 0, 5e-4, 0, 0, 0, 2.5e-5, 0, 0, 0, 0, 2.5e-5, 0, 0, 0, 0, 0, 0}
local from_vech = c.foot_gamma(1)
for i = 1, 6 do
  for j = 1, 6 do
    assert(math.abs(from_matrix[i][j] - from_vech[i][j]) <= 1e-12 * (1 + math.abs(from_matrix[i][j])),
           string.format("vech and matrix references differ at (%d, %d): %g vs %g", i, j, from_vech[i][j],
                         from_matrix[i][j]))
  end
end
-- (As one level this reference is not reachable on HRP-2: a joint that softens z also
-- softens x or y, which are asked stiff; the compliance README shows the hierarchy that
-- puts the soft z first. So no direction is asserted here, only the encoding.)
local K = c.K(1)
assert(#K == 30, "K has na entries")
for j = 1, #K do
  assert(K[j] >= 20 * (1 - 1e-12) and K[j] <= 2e4 * (1 + 1e-12), "K[" .. j .. "] = " .. K[j] .. " is outside [20, 2e4]")
end
assert(c.fault(1) == false, "no fault")
-- The solve is ok; the axes it misses are counted and named (the rotations, out of reach).
local diagnosis = c:diagnosis()
assert(diagnosis:sub(1, 4) == "ok; ", diagnosis)
assert(c.misses(1) > 0 and diagnosis:find("foot.rx: achieved", 1, true), diagnosis)
local error = c.foot_error(1)
assert(#error == 6 and math.abs(error[4] - (c.foot_gamma(1)[4][4] - 2.5e-5)) <= 1e-15, "foot_error is gamma - gamma* per axis")
local ok = pcall(function() c.foot_gamma_ref = {1, 2, 3} end)
assert(not ok or not pcall(function() return c.K(2) end), "a reference of the wrong size is refused")
print("compliance from Lua: ok")
