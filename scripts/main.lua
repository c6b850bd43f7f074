-- The main job: every scenario the project has, each in a fresh graph (its own
-- process), with its plots in out/. Fails if any scenario fails.
--   sotvsa scripts/main.lua [out_dir]
local out = arg and arg[1] or "out"
local sotvsa = arg[-1] or "sotvsa"
local scenarios = {
  "scripts/demo_filter.lua",            -- the kernel at work: a filter as a feedback loop
  "scripts/vsa/single_actuator.lua",    -- the paper's §V-A experiments, AwAS and MACCEPA
  "scripts/wholebody/balance.lua",      -- both stages on the humanoid: a push rejected on 30 VSAs
}
os.execute("mkdir -p " .. out .. " && rm -f " .. out .. "/vsa_metrics.csv")
local failed = {}
for _, s in ipairs(scenarios) do
  print("== " .. s)
  local ok = os.execute(string.format("%q %q %q", sotvsa, s, out))
  if not ok then failed[#failed + 1] = s end
end
print("plots and traces in " .. out .. "/")
if #failed > 0 then error("failed: " .. table.concat(failed, ", ")) end
