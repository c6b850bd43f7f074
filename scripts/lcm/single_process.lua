-- The deployment in one process (the reference for the two-process run): references and
-- joint stage plugged directly, run as fast as possible, traced.
--   sotvsa scripts/lcm/single_process.lua [csv] [seconds]
load_plugin("std")
local d = dofile("scripts/lcm/deployment.lua")
local csv, seconds = d.script_arguments("out/lcm_single_process.csv", 0.4)
local tau_ref, stiffness_ref = d.references()
local st = d.joint_stage(tau_ref, stiffness_ref)
sink(st.tau)
trace{tau_ref, st.tau, st.stiffness, file = csv}
local stats = run{seconds = seconds}
print("single process: " .. stats.summary)
