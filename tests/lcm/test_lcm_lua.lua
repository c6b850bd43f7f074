-- The Lua helpers over memq://: publish a signal in one line, subscribe to it, record it
-- and replay the log; the plugin itself is loaded with load_plugin("lcm").
-- Run by ctest as: sotvsa tests/lcm/test_lcm_lua.lua (from the source root).
local lcm = dofile("scripts/lcm/lcm.lua")
lcm.url = "memq://"
load_plugin("std")

local s = new("Sine", "s", {size = 2, frequency = 2, amplitude = 3})
local pub = lcm.publish(s.out, "LUA_S")
assert(lcm.publish(s.out, "LUA_S2") == pub, "the helper must reuse its publisher")
local fast = lcm.publish(s.out, "LUA_S10", {divisor = 10})
assert(fast ~= pub, "another divisor gets another publisher")
lcm.status("LUA_STATUS")

local sub = lcm.subscribe("LUA_S", {size = 2, timeout = 100, safe = {-1, -1}})
sink(sub.out)
local log = os.tmpname()
lcm.record(s.out, "LUA_S", log)

run{ticks = 2000, realtime = true}
assert(pub:dropped() == 0, "dropped " .. pub:dropped())
assert(pub:sent() == 2 * 2000 + 2, "sent " .. pub:sent())  -- two channels every tick, status at ticks 0 and 1000
assert(fast:sent() == 200, "the divisor-10 publisher sent " .. fast:sent())
assert(sub:accepted() > 1500, "accepted only " .. sub:accepted())
local t = now() - 1
local st = sub.source_tick(t)
assert(not sub.timed_out(t), "the subscriber timed out")
local got, want = sub.out(t), s.out(st)
assert(got[1] == want[1] and got[2] == want[2], "received values differ from the sent ones")

-- Replay the log into a subscriber on its own channel family.
local replayed = lcm.subscribe("LUA_S", {size = 2, name = "replayed", timeout = 100000})
sink(replayed.out)
delete(pub)
delete(fast)
lcm.replay(log)
run{ticks = 100, realtime = true}
assert(replayed:accepted() > 0, "nothing was replayed")
os.remove(log)

-- A robot state (q with a free-floating root and 2 joints, v, contact points, a foot's
-- wrench) through lcm.publish_robot_state and subscribe{type = "robot_state"}.
local rq = new("Constant", "rq", {value = {0.1, 0.2, 0.7, 0, 0, 0.6, 0.8, 0.3, -0.4}})
local rv = new("Constant", "rv", {value = {1, 2, 3, 4, 5, 6, 7, 8}})
local rc = new("Constant", "rc", {value = {1, 0, 1, 1}})
local rw = new("Constant", "rw", {value = {0, 0, 300, 1, 2, 3}})
lcm.publish_robot_state(rq.out, rv.out, rc.out, rw.out, "LUA_ROBOT")
local rs = lcm.subscribe("LUA_ROBOT", {type = "robot_state", nq = 9, nv = 8, contacts = 4, wrenches = 6})
sink(rs.q)
run{ticks = 200, realtime = true}
assert(rs:accepted() > 100 and rs.rejected(now() - 1) == 0, "robot state: accepted " .. rs:accepted() .. ", " ..
       rs:last_rejection())
for name, c in pairs{q = rq, v = rv, contact = rc, foot_wrench = rw} do
  local got, want = rs[name](now() - 1), c.out(now() - 1)
  for i = 1, #want do assert(got[i] == want[i], "robot state: " .. name .. " differs") end
end
local ok, why = pcall(lcm.subscribe, "LUA_X", {type = "robot"})
assert(not ok and tostring(why):find("robot_state"), "the type error lists robot_state: " .. tostring(why))
print("lcm.lua helpers: ok (" .. sub:accepted() .. " messages received, " .. replayed:accepted() .. " replayed)")
