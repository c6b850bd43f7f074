-- scripts/os_util.lua: os_util.plot says whether the PNG was made (callers check it and
-- must not print "wrote x.png" for a plot that failed or was interrupted), and
-- os_util.run says how a failed command ended. Run from the source root by ctest.
local os_util = dofile("scripts/os_util.lua")
local dir = assert(arg[1], "give a scratch directory")
os_util.mkdir(dir)

local ok, how = os_util.run({"sh", "-c", "exit 3"})
assert(ok == false and how == "exit status 3", tostring(how))
ok, how = os_util.run({"sh", "-c", "kill -INT $$"})
assert(ok == false and how == "killed by signal 2", "an interrupted command: " .. tostring(how))

local csv = dir .. "/t.csv"
local f = assert(io.open(csv, "w"))
f:write("tick,time,x[0]\n0,0,1\n1,0.0001,2\n2,0.0002,3\n")
f:close()
local png = dir .. "/t.png"
os.remove(png)
ok, how = os_util.plot(csv, png, "x", {"x[0]=x"})
assert(ok == true, "a good plot failed: " .. tostring(how))

ok, how = os_util.plot(dir .. "/missing.csv", dir .. "/missing.png", "x", {"x[0]=x"})
assert(ok == false and how:find("was not made", 1, true), tostring(how))
print("os_util: plot and run report failures")
