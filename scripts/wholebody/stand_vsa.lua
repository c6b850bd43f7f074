-- The HRP-2-sized humanoid standing on 30 variable-stiffness actuators: the whole-body
-- simulator's joints are the links of a VsaActuatorArray, each joint's motors driven by
-- its own MPC (one VsaMpcBank for the 30) tracking a joint PD around half-sitting.
--
--   robot.joint_q, joint_v --> PD (Constant, Sum, Gain) --> tau_ref --> bank.tau_ref
--   robot.joint_q, joint_v --> vsa.x, vsa.ddq (and robot.joint_v) --> bank.x, ddq, dq --> bank.motor_accel
--   --> vsa.motor_accel
--   vsa.tau --> robot.tau
--
-- The robot's outputs are its state, the unit delay that makes the loop legal; the
-- array's outputs are its motors and the robot's joint state at the same tick.
--
-- Two phases: (1) 1 s on ideal torque sources under a stiff, well-damped PD (the
-- simulation tests' gains) to settle the stance; (2) the VSAs take over, their springs
-- put at rest at the PD's torques of that instant (rest_at_torque), so the switch is an
-- equilibrium, and the damping is lowered to at most 0.5 of critical for each joint's own
-- inertia (the stiff PD's leg damping, up to ~1500 N m s/rad, rings with the VSA torque
-- lag: see tests/vsa/test_vsa_actuator_array.cpp). Then 1 s on the VSAs, traced.
--
--   sotvsa scripts/wholebody/stand_vsa.lua [out_dir] [seconds]
-- writes <out_dir>/stand_vsa.csv and stand_vsa.png, prints tracking metrics, and errors
-- out (non-zero exit) if the robot does not stand or an MPC faults.
local out = arg and arg[1] or "out"
local seconds = 1.0
if arg and arg[2] then
  seconds = tonumber(arg[2]) or error(string.format("seconds must be a number, got '%s'. usage: sotvsa " ..
                                                    "scripts/wholebody/stand_vsa.lua [out_dir] [seconds]", arg[2]), 0)
end
local os_util = dofile("scripts/os_util.lua")
os_util.mkdir(out)
dt(1e-4)

load_plugin("std")
load_plugin("simulation")
load_plugin("dynamics")
load_plugin("vsa")

local hrp2 = dofile("scripts/wholebody/hrp2.lua")
local urdf, joints, actuator = hrp2.urdf, hrp2.joints, hrp2.actuator
local diagonal, negated = hrp2.diagonal, hrp2.negated
local n = #joints

local robot = new("WholeBodySimulator", "robot")
robot.urdf = urdf
local q_half = robot.q(now())

-- Joint gains from the joint-space inertia at half-sitting (hrp2.gains).
local model = new("RobotDynamics", "model", {urdf = urdf})
set(model.q, q_half)
local kp, kd_settle, kd_vsa = hrp2.gains(model.M(now()), dt())
local q_ref = {}
for a = 1, n do q_ref[a] = q_half[7 + a] end
delete(model)

-- tau_ref = Kp (q_ref - q) - Kd q'
local pd = hrp2.joint_pd(robot, q_ref, kp, kd_settle)
local tau_ref = {out = pd.out}

-- Phase 1: settle on torque sources.
plug(tau_ref.out, robot.tau)
sink(robot.q)
run{seconds = 1.0}
local t_switch = now()
print(string.format("settled on torque sources: waist z %.5f m", robot.q(t_switch)[3]))

-- Phase 2: the VSAs between the PD and the robot.
pd.kd.matrix = diagonal(negated(kd_vsa))
local stage = hrp2.joint_stage(robot, pd.out, seconds)
local vsa, models, metrics = stage.vsa, stage.models, stage.metrics

local csv, png = out .. "/stand_vsa.csv", out .. "/stand_vsa.png"
local tracer = trace{name = "trace_stand", file = csv, decimation = 10, robot.q, tau_ref.out, vsa.tau, vsa.stiffness,
                     robot.foot_wrenches}
local z0 = robot.q(now())[3]
local stats = run{seconds = seconds}
tracer:close()

-- Metrics: torque tracking per joint, solver statistics, the stance.
local t0, t1 = t_switch * dt(), now() * dt()
local rms, worst, worst_rms, iterations, faults = hrp2.tracking(stage, t0, t1)
local z = robot.q(now())[3]
local w = robot.foot_wrenches(now())
print(string.format("on VSAs for %.2f s: waist z %.5f -> %.5f m; feet carry %.1f N", seconds, z0, z, w[3] + w[9]))
print(string.format("torque tracking: RMS %.4f N m over all joints; worst %s RMS %.4f N m; MPC iterations %.2f per tick, " ..
                    "faults %d; %.0f us per tick", rms, joints[worst], worst_rms, iterations, faults,
                    stats.compute_mean_us))
for _, a in ipairs({3, 4, 5, 14}) do
  local e = metrics[a]:errors(t0, t1)
  print(string.format("  %-14s %-8s tau_ref %7.2f N m  RMS error %.4f  peak %.4f N m  K %.0f N m/rad", joints[a],
                      models[a], tau_ref.out(now())[a], e[1], e[2], vsa.stiffness(now())[a]))
end

-- Plot: waist height, four joints' torque vs reference, their stiffnesses.
local function cols(fmt, list)
  local c = {}
  for _, a in ipairs(list) do c[#c + 1] = string.format(fmt, a - 1) end
  return table.concat(c, ",")
end
local shown = {3, 4, 5, 14}  -- r_hip_pitch, r_knee, r_ankle_pitch, chest_pitch
local torques = {}
for _, a in ipairs(shown) do
  torques[#torques + 1] = string.format("pd.out[%d],vsa.tau[%d]=%s torque [N m]", a - 1, a - 1, joints[a])
end
local panels = {"robot.q[2]=waist z [m]"}
for _, t in ipairs(torques) do panels[#panels + 1] = t end
panels[#panels + 1] = cols("vsa.stiffness[%d]", shown) .. "=stiffness [N m/rad]"
os_util.plot(csv, png, "HRP-2-sized humanoid standing on 30 VSAs", panels)
print("wrote " .. csv .. " and " .. png)

assert(not robot.diverged(now()), "the simulation diverged")
assert(math.abs(z - z0) < 2e-3, string.format("the waist moved %.4f m: the robot did not stand", z - z0))
assert(faults == 0, faults .. " MPC faults")
