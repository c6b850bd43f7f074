-- The RobotDynamics model options from the shell, as a user would: the joint name ->
-- index map built from joints(), idx_q and idx_v; the armature by joint name and as a
-- table reaching M; the load's warnings and strict_inertia. Run by ctest from the source
-- root.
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

-- A talos/romeo-like file (two links short of the triangle inequality, by 2.5 % and 80 %):
-- loaded with one warning naming both; refused with strict_inertia.
local path = os.tmpname()
local f = assert(io.open(path, "w"))
f:write([[<robot name="r">
  <link name="torso"><inertial><mass value="10"/><inertia ixx="0.3" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.3"/></inertial></link>
  <link name="gripper_motor"><inertial><mass value="0.2"/><inertia ixx="0.014" ixy="0" ixz="0" iyy="0.025" iyz="0" izz="0.04"/></inertial></link>
  <link name="shoulder"><inertial><mass value="1.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.05"/></inertial></link>
  <joint name="grip" type="continuous"><parent link="torso"/><child link="gripper_motor"/><axis xyz="0 0 1"/></joint>
  <joint name="shoulder_pitch" type="continuous"><parent link="torso"/><child link="shoulder"/><axis xyz="0 0 1"/></joint>
</robot>]])
f:close()
local lenient = new("RobotDynamics", "lenient", {urdf = path})
local w = lenient:warnings()
assert(not w:find("\n") and w:find("'gripper_motor'", 1, true) and w:find("'shoulder'", 1, true), "one warning naming both: " .. w)
local ok, err = pcall(new, "RobotDynamics", "strict", {strict_inertia = true, urdf = path})
os.remove(path)
assert(not ok and tostring(err):find("'gripper_motor'", 1, true) and tostring(err):find("'shoulder'", 1, true),
       "strict_inertia refuses the file naming both links: " .. tostring(err))
print("dynamics from Lua: index map, armature, warnings and strict_inertia as documented")
