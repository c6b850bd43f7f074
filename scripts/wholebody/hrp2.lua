-- The HRP-2-sized humanoid of scripts/models/hrp2_vsa.urdf as the whole-body scripts use
-- it: its actuated joints in the URDF's order, which actuator drives each, and joint PD
-- gains sized from the joint-space inertia at half-sitting.
--
--   local hrp2 = dofile("scripts/wholebody/hrp2.lua")
--   hrp2.joints[a], hrp2.actuator(name), hrp2.gains(M, dt) -> kp, kd_settle, kd_vsa
local hrp2 = {urdf = "scripts/models/hrp2_vsa.urdf"}

-- Actuated joints in order (legs, chest, head, arms), as the URDF and robot.md list them.
local joints = {}
for _, side in ipairs({"r", "l"}) do
  for _, j in ipairs({"hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll"}) do
    joints[#joints + 1] = side .. "_" .. j
  end
end
for _, j in ipairs({"chest_yaw", "chest_pitch", "head_yaw", "head_pitch"}) do joints[#joints + 1] = j end
for _, side in ipairs({"r", "l"}) do
  for _, j in ipairs({"shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_yaw", "wrist_pitch", "hand"}) do
    joints[#joints + 1] = side .. "_" .. j
  end
end
hrp2.joints = joints

-- The paper's assignment (§V-B): AwAS on the hips, MACCEPA on the knees; AwAS elsewhere.
function hrp2.actuator(name) return name:find("knee") and "MACCEPA" or "AwAS" end

-- Joint PD gains from the joint-space inertia M (nv x nv, Lua rows) at half-sitting:
-- stiffness by joint class; settling damping max(80, 0.1 M_jj / dt) on legs and chest
-- (stiff and well damped, for ideal torque sources), 0.7 of critical elsewhere; on VSAs
-- at most 0.5 of critical (more rings with the actuators' torque lag).
function hrp2.gains(M, dt)
  local kp, kd_settle, kd_vsa = {}, {}, {}
  for a, name in ipairs(joints) do
    local m_jj = M[6 + a][6 + a]
    local gain = 3000
    if name:find("head") then gain = 100 end
    if name:find("shoulder") or name:find("elbow") then gain = 300 end
    if name:find("wrist") or name:find("hand") then gain = 30 end
    kp[a] = gain
    kd_settle[a] = gain == 3000 and math.max(80, 0.1 * m_jj / dt) or 2 * 0.7 * math.sqrt(gain * m_jj)
    kd_vsa[a] = math.min(kd_settle[a], 2 * 0.5 * math.sqrt(gain * m_jj))
  end
  return kp, kd_settle, kd_vsa
end

function hrp2.diagonal(d)
  local m = {}
  for i = 1, #d do
    m[i] = {}
    for j = 1, #d do m[i][j] = (i == j) and d[i] or 0 end
  end
  return m
end

function hrp2.negated(v)
  local r = {}
  for i = 1, #v do r[i] = -v[i] end
  return r
end

return hrp2
