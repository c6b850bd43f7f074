-- A scenario's figures in one machine-readable file, <out>/<scenario>.metrics.csv, the
-- figures its printout and docs/results.md show. The regression runner
-- (scripts/regress/run.lua) compares them with the goldens; docs/results.md is rendered
-- from the goldens' copies. One row per figure:
--   metric,value,unit,kind,description
-- kind "result": a property of the simulated run (same binary, same inputs: the same
-- bits), compared; kind "timing": wall clock, reported but never compared.
--
--   local metrics = dofile("scripts/metrics.lua")
--   local m = metrics.new(out, "balance")
--   m:result("com_push_mm", 2.07, "mm", "CoM displacement at the end of the push")
--   m:timing("tick_us", 96.1, "us", "compute per 10 kHz tick")
--   m:write()                                    -- <out>/balance.metrics.csv
local metrics = {}
metrics.__index = metrics

function metrics.new(out, scenario)
  return setmetatable({path = out .. "/" .. scenario .. ".metrics.csv", rows = {}, seen = {}}, metrics)
end

-- A value as the file keeps it: every digit (%.17g round-trips a double), nan and inf
-- spelled out, nil (a figure that does not exist in this run, e.g. no recovery) empty.
function metrics.format(v)
  if v == nil then return "" end
  if type(v) == "boolean" then return v and "1" or "0" end
  if v ~= v then return "nan" end
  if v == math.huge then return "inf" end
  if v == -math.huge then return "-inf" end
  if math.type(v) == "integer" then return string.format("%d", v) end
  return string.format("%.17g", v)
end

-- The inverse of format: a number, or nil for an empty field, or nil and why.
function metrics.parse(s)
  if s == nil or s == "" then return nil end
  if s == "nan" or s == "-nan" then return 0 / 0 end
  if s == "inf" then return math.huge end
  if s == "-inf" then return -math.huge end
  local v = tonumber(s)
  if v == nil then return nil, "not a number: '" .. s .. "'" end
  return v
end

-- A trace's field (the tracer writes nan, inf as to_chars does): a number, NaN if empty
-- or not a number.
function metrics.parse_or_nan(s)
  return metrics.parse(s) or (0 / 0)
end

local function add(self, kind, name, value, unit, description)
  if not name:match("^[%w_.]+$") then
    error("metric name '" .. name .. "' must be letters, digits, '_' and '.'", 3)
  end
  if self.seen[name] then error("metric '" .. name .. "' recorded twice in " .. self.path, 3) end
  if value ~= nil and type(value) ~= "number" and type(value) ~= "boolean" then
    error("metric '" .. name .. "' must be a number, got " .. type(value), 3)
  end
  self.seen[name] = true
  self.rows[#self.rows + 1] = {name, metrics.format(value), unit or "", kind, ((description or ""):gsub(",", ";"))}
end

function metrics:result(name, value, unit, description) add(self, "result", name, value, unit, description) end
function metrics:timing(name, value, unit, description) add(self, "timing", name, value, unit, description) end

-- A paced run's deadline and compute figures (what `run{realtime = true}` returns), for a
-- loop at `rate` (e.g. "1 kHz"): timings, reported, never compared.
function metrics:run_timing(stats, rate)
  self:timing("deadline_misses", stats.deadline_misses, "", rate .. " deadlines missed")
  self:timing("compute_mean_us", stats.compute_mean_us, "us", "compute per " .. rate .. " tick")
  self:timing("compute_max_us", stats.compute_max_us, "us", "worst compute per " .. rate .. " tick")
end

function metrics:write()
  local f, why = io.open(self.path, "w")
  if not f then error("cannot write the metrics file " .. self.path .. ": " .. tostring(why), 2) end
  f:write("metric,value,unit,kind,description\n")
  for _, r in ipairs(self.rows) do f:write(table.concat(r, ","), "\n") end
  f:close()
  return self.path
end

-- Read a metrics file: a list of {name, value, unit, kind, description} in file order,
-- and a map name -> that entry.
function metrics.read(path)
  local f, why = io.open(path, "r")
  if not f then return nil, why end
  local header = f:read("l")
  if header ~= "metric,value,unit,kind,description" then
    f:close()
    return nil, path .. " is not a metrics file (header '" .. tostring(header) .. "')"
  end
  local list, by_name = {}, {}
  for line in f:lines() do
    local fields = {}
    for x in (line .. ","):gmatch("([^,]*),") do fields[#fields + 1] = x end
    local value, why = metrics.parse(fields[2])
    if why then
      f:close()
      return nil, string.format("%s line %d (%s): %s", path, #list + 2, tostring(fields[1]), why)
    end
    local e = {name = fields[1], value = value, text = fields[2], unit = fields[3],
               kind = fields[4], description = fields[5] or ""}
    list[#list + 1] = e
    by_name[e.name] = e
  end
  f:close()
  return list, by_name
end

return metrics
