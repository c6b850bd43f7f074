-- Publishes one channel of each sotvsa message type at 100 Hz for lcm-spy to decode: a
-- vector (a sine), a matrix (the humanoid's 3 x 36 centre-of-mass Jacobian), the joint
-- references and joint state of the two-process deployment's graph, and the status.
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
lcm.status("SOTVSA_STATUS", opts)
sink(st.tau)
print("publishing for " .. seconds .. " s")
run{seconds = seconds, realtime = true}
