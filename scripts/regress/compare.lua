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
local metrics = dofile("scripts/metrics.lua")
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
  if math.abs(golden) == math.huge or math.abs(now) == math.huge then return golden == now, nil, nil end
  if golden == now then return true, 0, bound_abs + bound_rel * math.abs(golden) end
  local d = math.abs(now - golden)
  local bound = bound_abs + bound_rel * math.abs(golden)
  return d <= bound, d, bound
end

-- A CSV file with a header line into {columns = {name...}, index = {name -> i}, rows = {{...}}}.
-- Empty fields and "nan" are NaN, "inf" and "-inf" infinities; a field that is not a
-- number is NaN too (a trace holds numbers only).
function compare.read_csv(path)
  local f, why = io.open(path, "r")
  if not f then return nil, "cannot read " .. path .. ": " .. tostring(why) end
  local header = f:read("l")
  if not header then
    f:close()
    return nil, path .. " is empty"
  end
  header = header:gsub("\r$", "")
  local t = {columns = {}, index = {}, rows = {}}
  for name in header:gmatch("[^,]+") do
    t.columns[#t.columns + 1] = name
    t.index[name] = #t.columns
  end
  for line in f:lines() do
    local r, i = {}, 0
    for x in (line:gsub("\r$", "") .. ","):gmatch("([^,]*),") do
      i = i + 1
      r[i] = metrics.parse_or_nan(x)
    end
    t.rows[#t.rows + 1] = r
  end
  f:close()
  return t
end

-- The spacing of a trace's rows in ticks (from its first two rows; 1 if it has one).
local function row_spacing(rows, ti)
  if #rows < 2 then return 1 end
  return rows[2][ti] - rows[1][ti]
end

-- The golden of one signal from a trace: at every `every`-th tick (tick % every == 0),
--   value        the signal there;
--   lo, hi       its minimum and maximum over the rows within `warp` ticks (the point's tube);
--   cell_lo, cell_hi   its minimum and maximum over the grid point's cell
--                [tick - every/2, tick + every/2) widened by `warp` (what a run may reach
--                between grid points); the last cell reaches a grid step past its point,
--                the trace's tail.
-- trace: read_csv's table with a "tick" column. Returns the tube, or nil and why.
function compare.tube(trace, column, every, warp)
  local ci, ti = trace.index[column], trace.index["tick"]
  if not ci then return nil, "no column '" .. column .. "'" end
  if not ti then return nil, "the trace has no 'tick' column" end
  local rows = trace.rows
  local spacing = row_spacing(rows, ti)
  if every % spacing ~= 0 then
    return nil, string.format("its rows are %d ticks apart: the grid's `every` (%d) must be a multiple of that",
                              spacing, every)
  end
  -- min and max of the rows with from <= tick <= to; `start` remembers where the last
  -- window began (the windows move forward with the grid), so the scan is linear.
  local function range_over(start, from, to)
    while start[1] <= #rows and rows[start[1]][ti] < from do start[1] = start[1] + 1 end
    local lo, hi = math.huge, -math.huge
    local j = start[1]
    while j <= #rows and rows[j][ti] <= to do
      local v = rows[j][ci]
      if v == v then lo, hi = math.min(lo, v), math.max(hi, v) end
      j = j + 1
    end
    if lo > hi then return 0 / 0, 0 / 0 end
    return lo, hi
  end
  local point_start, cell_start = {1}, {1}
  local out = {ticks = {}, value = {}, lo = {}, hi = {}, cell_lo = {}, cell_hi = {}}
  local half = every // 2
  local last_grid = -math.huge
  for _, r in ipairs(rows) do
    if r[ti] % every == 0 then last_grid = r[ti] end
  end
  for _, r in ipairs(rows) do
    local tick = r[ti]
    if tick % every == 0 then
      local n = #out.ticks + 1
      out.ticks[n], out.value[n] = tick, r[ci]
      out.lo[n], out.hi[n] = range_over(point_start, tick - warp, tick + warp)
      -- the last cell also takes the trace's tail, up to a grid step past its point
      local cell_end = (tick == last_grid) and (tick + every - 1) or (tick + (every - half) - 1)
      out.cell_lo[n], out.cell_hi[n] = range_over(cell_start, tick - half - warp, cell_end + warp)
    end
  end
  if #out.ticks == 0 then
    return nil, string.format("no row falls on the grid of every %d ticks (first row at tick %s)", every,
                              tostring(rows[1] and rows[1][ti]))
  end
  return out
end

local function is_special(x) return x ~= x or x == math.huge or x == -math.huge end

-- The scale a signal's tolerance is relative to: its range over the run, but at least
-- 1e-3 of its magnitude (a signal that hardly moves, such as a CoM height, is judged
-- against 1e-3 of its size rather than against its micrometres of motion).
function compare.scale(tube)
  local lo, hi, mag = math.huge, -math.huge, 0
  for k = 1, #tube.ticks do
    for _, v in ipairs{tube.value[k], tube.cell_lo[k], tube.cell_hi[k]} do
      if not is_special(v) then lo, hi, mag = math.min(lo, v), math.max(hi, v), math.max(mag, math.abs(v)) end
    end
  end
  if lo > hi then return 0 end
  return math.max(hi - lo, 1e-3 * mag)
end

-- A signal of the run (trace table, column) against its golden tube (compare.tube).
-- Each grid point's value must lie in [lo - tol, hi + tol], and every run sample of its
-- cell in [cell_lo - tol, cell_hi + tol]; tol = abs + rel * compare.scale. NaN and
-- infinities must match exactly. The run must cover the golden's grid and no more.
-- Returns: passed, worst (largest distance outside), worst_tick, max_diff (largest
-- |now - golden| at the grid points), tol, scale, error (why, when it is not a tolerance).
function compare.signal(golden, trace, column, rule)
  local ci, ti = trace.index[column], trace.index["tick"]
  local res = {passed = false, worst = 0, worst_tick = nil, max_diff = 0}
  if not ci then
    res.error = "the run has no column '" .. column .. "'"
    return res
  end
  local scale = compare.scale(golden)
  local tol = (rule.abs or 0) + (rule.rel or 0) * scale
  res.scale, res.tol = scale, tol
  local function outside(v, lo, hi, g)
    if is_special(g) or is_special(lo) or is_special(hi) then
      if v == g or (v ~= v and g ~= g) then return 0 end
      return math.huge
    end
    if is_special(v) then return math.huge end
    return math.max(0, lo - v, v - hi)
  end
  local function note(d, tick)
    if d > res.worst then res.worst, res.worst_tick = d, tick end
  end
  -- the run's rows by grid cell: k = the golden's grid index the tick belongs to
  local every = #golden.ticks > 1 and (golden.ticks[2] - golden.ticks[1]) or 1
  local first, last = golden.ticks[1], golden.ticks[#golden.ticks]
  local half = every // 2
  local at_grid, beyond = {}, 0
  for _, r in ipairs(trace.rows) do
    local tick, v = r[ti], r[ci]
    local k = math.min((tick - first + half) // every + 1, #golden.ticks)  -- the last cell takes the tail
    if tick > last + every - 1 then
      beyond = beyond + 1
    elseif k >= 1 then
      note(outside(v, golden.cell_lo[k], golden.cell_hi[k], golden.value[k]), tick)
      if tick == golden.ticks[k] then at_grid[k] = v end
    end
  end
  local missing = 0
  res.beyond = beyond
  for k, tick in ipairs(golden.ticks) do
    local v = at_grid[k]
    if v == nil then
      missing = missing + 1
    else
      local g = golden.value[k]
      note(outside(v, golden.lo[k], golden.hi[k], g), tick)
      if not is_special(v) and not is_special(g) then res.max_diff = math.max(res.max_diff, math.abs(v - g)) end
    end
  end
  res.missing = missing
  if missing > 0 then
    res.error = string.format("the run lacks %d of the golden's %d grid samples (a shorter run, or a trace " ..
                              "written with a coarser decimation)", missing, #golden.ticks)
  elseif beyond > 0 then
    res.error = string.format("the run has %d rows past the golden's end (t = %.4f s): a longer run; --update if " ..
                              "intended", beyond, last * 1e-4)
  elseif res.worst == math.huge then
    res.error = string.format("NaN or an infinity where the golden differs, at t = %.4f s", res.worst_tick * 1e-4)
  end
  res.passed = res.error == nil and res.worst <= tol
  return res
end

return compare
