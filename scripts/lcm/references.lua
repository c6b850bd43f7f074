-- Process B of the two-process deployment: sends the joint references over LCM (the
-- scenario generators, until the whole-body stage exists) and receives the measured
-- joint state back, in real time at 10 kHz.
--   LCM_DEFAULT_URL=... sotvsa scripts/lcm/references.lua [csv] [seconds]
load_plugin("std")
local lcm = dofile("scripts/lcm/lcm.lua")
local d = dofile("scripts/lcm/deployment.lua")
local csv, seconds = d.script_arguments("out/lcm_references.csv", 0.4)

local tau_ref, stiffness_ref = d.references()
local pub = lcm.publish_joint_references(tau_ref, stiffness_ref, d.channels.references)
lcm.status("SOTVSA_STATUS_REFERENCES")
local state = d.subscribe_state(lcm, {timeout = 200, name = "state"})
sink(state.tau)
trace{tau_ref, state.tau, state.stiffness, state.source_tick, state.timed_out, file = csv}

local stats = run{seconds = seconds, realtime = true}
print("references: " .. stats.summary)
print(string.format("references: sent %d, dropped %d; state accepted %d, rejected %d", pub:sent(), pub:dropped(),
                    state:accepted(), state.rejected(now() - 1)))
if state:last_rejection() ~= "" then print("references: last rejected state: " .. state:last_rejection()) end
