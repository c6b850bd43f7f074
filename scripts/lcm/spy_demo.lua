-- Publishes one channel of each sotvsa message type at 100 Hz for lcm-spy to decode: a
-- vector (a sine), a matrix (the humanoid's 3 x 36 centre-of-mass Jacobian), the joint
-- references and joint state of the two-process deployment's graph, the humanoid's
-- robot state (the whole-body deployment's) and the status.
--   LCM_DEFAULT_URL=... sotvsa scripts/lcm/spy_demo.lua [seconds]
load_plugin("std")
local lcm = dofile("scripts/lcm/lcm.lua")
local d = dofile("scripts/lcm/deployment.lua")
local seconds = tonumber(arg and arg[1]) or 10
dt(1e-4)
local tau_ref, stiffness_ref = d.references()
local st = d.joint_stage(tau_ref, stiffness_ref)
local sine = new("Sine", "sine", {size = 3, frequency = 1, amplitude = 2})
load_plugin("dynamics")
local robot = new("RobotDynamics", "robot", {urdf = "scripts/models/hrp2_vsa.urdf"})
local opts = {divisor = 100}  -- 100 Hz: enough to watch
lcm.publish(sine.out, "SOTVSA_SINE", opts)
lcm.publish(robot.Jcom, "SOTVSA_JCOM", opts)
lcm.publish_joint_references(tau_ref, stiffness_ref, d.channels.references, opts)
lcm.publish_joint_state(st.q, st.dq, st.tau, st.stiffness, d.channels.state, opts)
-- The humanoid's state as the two-process whole-body deployment sends it (robot_state_t),
-- held at its initial posture (a simulator's first values, as constants).
load_plugin("simulation")
local probe = new("WholeBodySimulator", "probe")
probe.urdf = "scripts/models/hrp2_vsa.urdf"
local held = {}
for _, s in ipairs{"q", "v", "contacts", "foot_wrenches"} do held[s] = new("Constant", "robot_" .. s, {value = probe[s](now())}).out end
delete(probe)
lcm.publish_robot_state(held.q, held.v, held.contacts, held.foot_wrenches, "SOTVSA_ROBOT_STATE", opts)
lcm.status("SOTVSA_STATUS", opts)
sink(st.tau)
print("publishing for " .. seconds .. " s")
run{seconds = seconds, realtime = true}
