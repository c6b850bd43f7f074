-- Process A of the two-process deployment: the joint stage. It receives the references
-- over LCM (watchdog: after 50 ms without them it holds zero torque at the rest
-- stiffness), runs the MPCs and simulators at 10 kHz in real time, and publishes the
-- measured joint state and its status.
--   LCM_DEFAULT_URL=... sotvsa scripts/lcm/joint_stage.lua [csv] [seconds]
-- Start it first (it waits for references, holding the safe value), then references.lua.
load_plugin("std")
local lcm = dofile("scripts/lcm/lcm.lua")
local d = dofile("scripts/lcm/deployment.lua")
local csv, seconds = d.script_arguments("out/lcm_joint_stage.csv", 1.0)

local n = #d.joints
local safe = {}
for i = 1, n do safe[i] = 0 end  -- no torque ...
local _, rest = d.references()    -- ... at the rest stiffness (the generators are unused here)
for i, k in ipairs(rest.value) do safe[n + i] = k end
local refs = d.subscribe_references(lcm, {timeout = 500, safe = safe, name = "references"})
local st = d.joint_stage(refs.tau_ref, refs.stiffness_ref)
local pub = lcm.publish_joint_state(st.q, st.dq, st.tau, st.stiffness, d.channels.state)
lcm.status("SOTVSA_STATUS_JOINT_STAGE")
sink(refs.timed_out)
trace{refs.tau_ref, refs.stiffness_ref, refs.timed_out, refs.source_tick, st.tau, file = csv}

local stats = run{seconds = seconds, realtime = true}
print("joint stage: " .. stats.summary)
print(string.format("joint stage: references accepted %d, rejected %d; state sent %d, dropped %d",
                    refs:accepted(), refs.rejected(now() - 1), pub:sent(), pub:dropped()))
if refs:last_rejection() ~= "" then print("joint stage: last rejected reference: " .. refs:last_rejection()) end
