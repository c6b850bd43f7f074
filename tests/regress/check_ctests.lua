-- The ctests made from scripts/regress/scenarios.lua (tests/regress/CMakeLists.txt reads
-- the names with a pattern) are the fast scenarios, all of them: a declaration the
-- pattern misses would otherwise get no ctest without a word.
--   sotvsa tests/regress/check_ctests.lua <name of each regress.<name> ctest> ...
local declared = {}
for _, s in ipairs(dofile("scripts/regress/scenarios.lua")) do
  if s.fast then declared[s.name] = true end
end
local registered, problems = {}, {}
for _, name in ipairs(arg) do
  registered[name] = true
  if not declared[name] then problems[#problems + 1] = "ctest regress." .. name .. " is not a fast scenario" end
end
for name in pairs(declared) do
  if not registered[name] then
    problems[#problems + 1] = "fast scenario " .. name .. " has no ctest: write its entry on one line, " ..
                              "`  <helper>{name = \"" .. name .. "\", ...}`, as the others"
  end
end
table.sort(problems)
if #problems > 0 then error(table.concat(problems, "\n"), 0) end
print(#arg .. " ctests, one per fast scenario")
