-- Comparing a run with its golden: the metrics one by one, the traces as tubes.
--
-- A metric passes when |now - golden| <= abs + rel |golden| (both absent, or both NaN,
-- also pass). A traced signal passes when, at every time t of the golden's grid, its
-- value lies in the golden's tube: [lo(t) - tol, hi(t) + tol], where lo and hi are the
-- golden's own minimum and maximum over [t - warp, t + warp] (taken from the full-rate
-- trace when the golden was written: a step that comes one tick later still passes
-- with warp = 1 tick), and tol = abs + rel * (the golden's largest |value|), so a signal
-- is judged against its own scale and not point by point near its zero crossings.
--
-- Pure functions on Lua tables; tests/regress/test_compare.lua checks them.
local compare = {}

-- The tolerance that applies to `name`: the first rule of `rules` whose pattern
-- (a Lua pattern anchored at both ends) matches, else rules.default.
function compare.rule_for(rules, name)
  for _, r in ipairs(rules or {}) do
    if name:match("^" .. r[1] .. "$") then return r end
  end
  return (rules and rules.default) or {abs = 0, rel = 0}
end

local function is_nan(x) return x ~= x end

-- One metric: passed, |difference| (nil when a side is absent), the allowed bound.
function compare.metric(golden, now, rule)
  local bound_abs, bound_rel = rule.abs or 0, rule.rel or 0
  if golden == nil or now == nil then return golden == now, nil, nil end
  if is_nan(golden) or is_nan(now) then return is_nan(golden) and is_nan(now), nil, nil end
  if golden == now then return true, 0, bound_abs + bound_rel * math.abs(golden) end
  local d = math.abs(now - golden)
  local bound = bound_abs + bound_rel * math.abs(golden)
  return d <= bound, d, bound
end

-- A CSV file with a header line into {columns = {name...}, index = {name -> i}, rows = {{...}}}.
-- Empty fields and "nan" are NaN.
function compare.read_csv(path)
  local f, why = io.open(path, "r")
  if not f then return nil, "cannot read " .. path .. ": " .. tostring(why) end
  local header = f:read("l")
  if not header then
    f:close()
    return nil, path .. " is empty"
  end
  local t = {columns = {}, index = {}, rows = {}}
  for name in header:gmatch("[^,]+") do
    t.columns[#t.columns + 1] = name
    t.index[name] = #t.columns
  end
  for line in f:lines() do
    local r, i = {}, 0
    for x in (line .. ","):gmatch("([^,]*),") do
      i = i + 1
      r[i] = tonumber(x) or (0 / 0)
    end
    t.rows[#t.rows + 1] = r
  end
  f:close()
  return t
end

-- The golden of one signal from a full-rate trace: at every `every`-th tick (tick % every
-- == 0), its value and the minimum and maximum over the rows within `warp` ticks.
-- trace: read_csv's table with a "tick" column; returns {ticks, value, lo, hi} lists.
function compare.tube(trace, column, every, warp)
  local ci, ti = trace.index[column], trace.index["tick"]
  if not ci then return nil, "no column '" .. column .. "'" end
  if not ti then return nil, "the trace has no 'tick' column" end
  local rows = trace.rows
  local out = {ticks = {}, value = {}, lo = {}, hi = {}}
  local first = 1
  for i, r in ipairs(rows) do
    local tick = r[ti]
    if tick % every == 0 then
      while rows[first][ti] < tick - warp do first = first + 1 end
      local lo, hi = math.huge, -math.huge
      local j = first
      while j <= #rows and rows[j][ti] <= tick + warp do
        local v = rows[j][ci]
        if v == v then lo, hi = math.min(lo, v), math.max(hi, v) end
        j = j + 1
      end
      local n = #out.ticks + 1
      out.ticks[n], out.value[n] = tick, r[ci]
      out.lo[n], out.hi[n] = (lo <= hi) and lo or (0 / 0), (lo <= hi) and hi or (0 / 0)
    end
    local _ = i
  end
  return out
end

-- A signal of the run (trace table, column) against its golden tube
-- ({ticks, value, lo, hi}). Returns a result table:
--   passed, worst (largest distance outside the tube), worst_tick, max_diff (largest
--   |now - golden| at the grid points, for the report), tol, scale, missing (grid ticks
--   the run does not have).
function compare.signal(golden, trace, column, rule)
  local ci, ti = trace.index[column], trace.index["tick"]
  local res = {passed = false, worst = 0, worst_tick = nil, max_diff = 0, missing = 0}
  if not ci then
    res.error = "the run has no column '" .. column .. "'"
    return res
  end
  local by_tick = {}
  for _, r in ipairs(trace.rows) do by_tick[r[ti]] = r[ci] end
  local scale = 0
  for _, v in ipairs(golden.value) do
    if v == v then scale = math.max(scale, math.abs(v)) end
  end
  local tol = (rule.abs or 0) + (rule.rel or 0) * scale
  res.scale, res.tol = scale, tol
  for k, tick in ipairs(golden.ticks) do
    local v = by_tick[tick]
    if v == nil then
      res.missing = res.missing + 1
    else
      local lo, hi, g = golden.lo[k], golden.hi[k], golden.value[k]
      local outside
      if is_nan(g) or is_nan(lo) then
        outside = is_nan(v) and 0 or math.huge
      elseif is_nan(v) then
        outside = math.huge
      else
        outside = math.max(0, lo - v, v - hi)
        res.max_diff = math.max(res.max_diff, math.abs(v - g))
      end
      if outside > res.worst then res.worst, res.worst_tick = outside, tick end
    end
  end
  if res.missing > 0 then
    res.error = string.format("the run lacks %d of the golden's %d samples (shorter run?)", res.missing,
                              #golden.ticks)
  end
  res.passed = res.missing == 0 and res.worst <= tol
  return res
end

return compare
