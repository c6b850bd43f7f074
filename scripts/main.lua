-- The main job: every scenario the project has, with its plots in out/.
--   sotvsa scripts/main.lua [out_dir]
local out = arg and arg[1] or "out"
local scenarios = {"scripts/demo_filter.lua", "scripts/vsa/single_actuator.lua"}
for _, s in ipairs(scenarios) do
  print("== " .. s)
  arg = {[0] = s, out}
  dofile(s)
end
print("plots in " .. out .. "/")
