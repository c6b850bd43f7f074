-- The RobotDynamics model options from the shell, as a user would: the joint name ->
-- index map built from joints(), idx_q and idx_v; the armature by joint name and as a
-- table reaching M; the load's warnings. Run by ctest from the source root.
load_plugin("dynamics")
local robot = new("RobotDynamics", "robot", {urdf = "scripts/models/hrp2_vsa.urdf"})
local nv = robot:nv()

-- The map a user needs to exchange q, v or tau with another tool (0-based indices).
local map = {}
for name in robot:joints():gmatch("%S+") do map[name] = {q = robot:idx_q(name), v = robot:idx_v(name)} end
assert(map.root_joint.q == 0 and map.root_joint.v == 0, "the free flyer comes first")
assert(map.r_hip_yaw.q == 7 and map.r_hip_yaw.v == 6, "r_hip_yaw after the free flyer")
assert(map.l_hand.v == nv - 1, "l_hand is the last dof")
assert(not pcall(robot.idx_v, robot, "no_such_joint"), "an unknown joint is an error")
assert(robot:warnings() == "", "the HRP-2 model loads without a warning")

-- The armature of one joint reaches M's diagonal (Lua tables are 1-based).
local k = map.r_knee.v + 1
local before = robot.M(0)[k][k]
robot:set_armature("r_knee", 0.25)
local after = robot.M(1)[k][k]
assert(math.abs(after - before - 0.25) < 1e-12, string.format("M[knee][knee] moved by %g, not 0.25", after - before))
assert(robot.armature[k] == 0.25, "the parameter reads the armature back")

-- The whole vector at once; a wrong size is refused and the armature kept.
local rotors = {}
for i = 1, nv do rotors[i] = i > 6 and 0.1 or 0 end
robot.armature = rotors
assert(math.abs(robot.M(2)[k][k] - before - 0.1) < 1e-12, "the table sets every dof")
assert(not pcall(function() robot.armature = {1, 2, 3} end), "a wrong size is refused")
assert(robot.armature[k] == 0.1, "and the armature kept")
print("dynamics from Lua: index map, armature and warnings as documented")
