-- The shipped deployment's subscribers have bounds (scripts/lcm/deployment.lua, used by
-- joint_stage.lua and references.lua): a 1e6 N m torque reference is rejected, counted
-- and reported, never tracked (it was accepted and tracked for 1 ms), and a good one is
-- taken; a measured state outside the joints' range is rejected the same way. memq://.
-- Run by ctest as: sotvsa tests/lcm/test_lcm_deployment_bounds.lua (from the source root).
local lcm = dofile("scripts/lcm/lcm.lua")
lcm.url = "memq://"
load_plugin("std")
local d = dofile("scripts/lcm/deployment.lua")

local refs = d.subscribe_references(lcm, {timeout = 1000000, safe = {0, 0, 720, 235}, name = "references"})
local tau = new("Constant", "tau", {value = {1e6, 1}})
local K = new("Constant", "K", {value = {720, 235}})
lcm.publish_joint_references(tau.out, K.out, d.channels.references)
sink(refs.tau_ref)
run{ticks = 300, realtime = true}
assert(refs:rejected_values() > 0, "the 1e6 N m reference was not rejected")
assert(refs:accepted() == 0, "a 1e6 N m reference was accepted " .. refs:accepted() .. " times")
assert(refs:last_rejection():find("element 0 = 1000000.000000 is out of its bounds", 1, true), refs:last_rejection())
assert(refs.tau_ref(now() - 1)[1] == 0, "the joint stage tracks " .. refs.tau_ref(now() - 1)[1] .. " N m")

tau.value = {5, 1}  -- within the budget: taken
run{ticks = 300, realtime = true}
assert(refs:accepted() > 0, "a good reference was not accepted")
assert(refs.tau_ref(now() - 1)[1] == 5, "got " .. refs.tau_ref(now() - 1)[1])

local state = d.subscribe_state(lcm, {timeout = 1000000, name = "state"})
local q = new("Constant", "q", {value = {10, 0}})  -- 10 rad: no joint gets there
local zero = new("Constant", "zero", {value = {0, 0}})
lcm.publish_joint_state(q.out, zero.out, zero.out, K.out, d.channels.state)
sink(state.q)
run{ticks = 300, realtime = true}
assert(state:accepted() == 0 and state:rejected_values() > 0, "a 10 rad joint position was accepted")
print("deployment subscribers: bounded (" .. refs:rejected_values() .. " references and " .. state:rejected_values() ..
      " states rejected)")
