-- The main job: every scenario the project has, each in a fresh graph (its own
-- process), with its plots in out/. Fails if any scenario fails.
--   sotvsa scripts/main.lua [out_dir]
local out = arg and arg[1] or "out"
local sotvsa = arg[-1] or "sotvsa"
-- Each: the script, and what follows the output directory on its command line.
local scenarios = {
  {"scripts/demo_filter.lua"},           -- the kernel at work: a filter as a feedback loop
  {"scripts/vsa/single_actuator.lua"},   -- the paper's §V-A experiments, AwAS and MACCEPA
  -- both stages on the humanoid, torques and stiffnesses: a 40 N push on 30 VSAs
  {"scripts/wholebody/balance.lua", "1.0", "40", "compliance"},
  -- the paper's whole-body experiment: a vertical jump on 30 VSAs, compliant landing
  {"scripts/wholebody/jump.lua", "actuators=vsa", "compliance"},
}
local os_util = dofile("scripts/os_util.lua")
os_util.mkdir(out)
local failed = {}
for _, s in ipairs(scenarios) do
  print("== " .. table.concat(s, " "))
  local words = {sotvsa, s[1], out}
  for i = 2, #s do words[#words + 1] = s[i] end
  local ok = os_util.run(words)
  if not ok then failed[#failed + 1] = s[1] end
end
print("plots and traces in " .. out .. "/")
if #failed > 0 then error("failed: " .. table.concat(failed, ", ")) end
