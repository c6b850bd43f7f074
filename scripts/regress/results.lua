-- docs/results.md from docs/results.md.in: every figure of the scenarios written as a
-- placeholder {{scenario:metric|format}} (format a Lua string.format spec, %.3g by
-- default; a scale with *, e.g. {{jump_vsa:t_lift|%.1f*1000}} for milliseconds) is
-- replaced by the golden's value (tests/regress/golden/<scenario>/metrics.csv). One source
-- for the figures: the goldens, rewritten by `run.lua --update` in a reviewed commit.
--
--   sotvsa scripts/regress/results.lua            render docs/results.md
--   sotvsa scripts/regress/results.lua --check    fail if docs/results.md is not what
--                                                 the goldens render (ctest)
local metrics = dofile("scripts/metrics.lua")
local os_util = dofile("scripts/os_util.lua")

local template_path, page_path = "docs/results.md.in", "docs/results.md"
local check = arg and arg[1] == "--check"
if arg and arg[1] and not check then error("usage: sotvsa scripts/regress/results.lua [--check]", 0) end

local template = os_util.read_file(template_path) or error("cannot read " .. template_path, 0)
local goldens, problems = {}, {}
local function golden(scenario)
  if goldens[scenario] == nil then
    local _, by_name = metrics.read("tests/regress/golden/" .. scenario .. "/metrics.csv")
    goldens[scenario] = by_name or false
  end
  return goldens[scenario]
end

local line_of = {}
do
  local n = 1
  for pos in template:gmatch("()\n") do
    line_of[#line_of + 1] = {pos, n}
    n = n + 1
  end
end
local function line_at(pos)
  for _, e in ipairs(line_of) do if pos <= e[1] then return e[2] end end
  return #line_of + 1
end

local page = template:gsub("(){{([%w_]+):([%w_.]+)|?([^}]*)}}", function(pos, scenario, name, spec)
  local g = golden(scenario)
  local where = string.format("%s:%d", template_path, line_at(pos))
  if not g then
    problems[#problems + 1] = where .. ": no golden for scenario '" .. scenario .. "'"
    return "??"
  end
  local e = g[name]
  if not e then
    problems[#problems + 1] = where .. ": scenario '" .. scenario .. "' has no figure '" .. name .. "'"
    return "??"
  end
  if e.value == nil then return "–" end
  local format, scale = spec:match("^([^*]*)%*?(.*)$")
  if format == "" then format = "%.3g" end
  local v = e.value * (tonumber(scale) or 1)
  local ok, text = pcall(string.format, format, (format:match("d$") and math.floor(v + 0.5)) or v)
  if not ok then
    problems[#problems + 1] = where .. ": bad format '" .. spec .. "'"
    return "??"
  end
  return text
end)
if #problems > 0 then error(table.concat(problems, "\n"), 0) end

local header = "<!-- Generated from docs/results.md.in and the goldens by scripts/regress/results.lua: edit the template. -->\n"
page = header .. page
-- Where two texts first differ: the line number and each one's line there.
local function first_difference(a, b)
  local function lines(s)
    local t = {}
    for l in (s .. "\n"):gmatch("(.-)\n") do t[#t + 1] = l end
    return t
  end
  local la, lb = lines(a), lines(b)
  for i = 1, math.max(#la, #lb) do
    if la[i] ~= lb[i] then return i, la[i] or "(end of file)", lb[i] or "(end of file)" end
  end
end

if check then
  local on_disk, why = os_util.read_file(page_path)
  if not on_disk then error("cannot read " .. page_path .. " (" .. tostring(why) .. ")", 0) end
  if on_disk ~= page then
    local line, has, renders = first_difference(on_disk, page)
    error(string.format("%s is not what the goldens and %s render: first at line %d, it has\n  %s\nwhere the " ..
                        "goldens give\n  %s\nrun `build/bin/sotvsa scripts/regress/results.lua` and commit it",
                        page_path, template_path, line, has, renders), 0)
  end
  print(page_path .. " shows the goldens' figures")
else
  local f = assert(io.open(page_path, "wb"))
  f:write(page)
  f:close()
  print("wrote " .. page_path)
end
