-- The regression runs: every scenario of scripts/regress/scenarios.lua run in its own
-- process, its figures (<scenario>.metrics.csv) and chosen traced signals compared with
-- the goldens in tests/regress/golden/<name>/, a table printed, a report written.
--
--   sotvsa scripts/regress/run.lua [options] [name ...]      (names: all if none; Lua
--                                                             patterns, e.g. 'jump.*')
--   --fast          only the scenarios marked fast (what CI runs)
--   --update        rewrite the goldens of the scenarios run, printing what moved
--   --out DIR       where the runs write (default out/regress)
--   --golden DIR    the goldens' directory (default tests/regress/golden)
--   --plot          a report PNG for every scenario run, not only the failed ones
--   --list          list the scenarios and exit
--   --quiet         print only the rows that fail (and each scenario's summary)
--
-- Exit status 1 when any scenario fails: its script failed, a metric or a signal left
-- its tolerance, or a golden is missing. The report (index.html and a PNG per failed
-- scenario overlaying golden and now) is in <out>/report/.

-- A usage error or a failed set: the message on stderr and exit status 1, no traceback.
local function fail(message)
  io.stderr:write("error: ", message, "\n")
  os.exit(1)
end

-- Paths are the checkout's: run from its root (as the ctests do).
if not io.open("scripts/regress/compare.lua") then
  fail("run from the repository's root (scripts/regress/ is not here): cd to it, then " ..
       "build/bin/sotvsa scripts/regress/run.lua")
end
local compare = dofile("scripts/regress/compare.lua")
local metrics = dofile("scripts/metrics.lua")
local os_util = dofile("scripts/os_util.lua")
local golden_io = dofile("scripts/regress/golden.lua")

local usage = "usage: sotvsa scripts/regress/run.lua [--fast] [--update] [--out DIR] [--golden DIR] [--plot] [--list] [--quiet] " ..
              "[name ...]"
local sotvsa = arg[-1] or "sotvsa"
local opt = {out = "out/regress", names = {}}
do
  local i = 1
  while arg[i] do
    local a = arg[i]
    if a == "--fast" then opt.fast = true
    elseif a == "--update" then opt.update = true
    elseif a == "--plot" then opt.plot = true
    elseif a == "--list" then opt.list = true
    elseif a == "--quiet" then opt.quiet = true
    elseif a == "--out" or a == "--golden" then
      i = i + 1
      opt[a:sub(3)] = arg[i] or fail(a .. " needs a directory. " .. usage)
    elseif a:sub(1, 2) == "--" then fail("unknown option " .. a .. ". " .. usage)
    else opt.names[#opt.names + 1] = a end
    i = i + 1
  end
end

if opt.golden then golden_io.root = opt.golden end
local all = dofile("scripts/regress/scenarios.lua")
local selected, matched = {}, {}
for _, s in ipairs(all) do
  local wanted = #opt.names == 0
  for _, pattern in ipairs(opt.names) do
    if s.name:match("^" .. pattern .. "$") then wanted, matched[pattern] = true, true end
  end
  if wanted and (not opt.fast or s.fast) then selected[#selected + 1] = s end
end
if opt.list then
  for _, s in ipairs(all) do
    if not opt.fast or s.fast then
      print(string.format("%-24s %-5s %s", s.name, s.fast and "fast" or "", table.concat(s.command, " ")))
    end
  end
  return
end
local names = {}
for _, s in ipairs(all) do names[#names + 1] = s.name end
for _, pattern in ipairs(opt.names) do
  if not matched[pattern] then
    fail("no scenario matches '" .. pattern .. "'; there are: " .. table.concat(names, " ") .. " (--list)")
  end
end
if #selected == 0 then fail("no fast scenario matches " .. table.concat(opt.names, " ")) end
do  -- the runs' directories are deleted and rewritten: never where the goldens are
  local out = opt.out:gsub("/+$", "")
  if out == golden_io.root or out:sub(1, #golden_io.root + 1) == golden_io.root .. "/" or out == "." or out == "" then
    fail("--out " .. opt.out .. " would overwrite the goldens or the checkout: give a directory of its own")
  end
end

local function shell_out(command)
  local p = io.popen(command .. " 2>/dev/null")
  if not p then return "" end
  local text = p:read("a") or ""
  p:close()
  return (text:gsub("%s+$", ""))
end
local function wall() return tonumber(shell_out("date +%s.%N")) or os.time() end

-- Where and how this run's numbers were made (recorded with every golden written).
local provenance = golden_io.provenance(sotvsa, shell_out)

os_util.mkdir(opt.out)
local report_dir = opt.out .. "/report"
os_util.mkdir(report_dir)

local function fmt(v)
  if v == nil then return "-" end
  if type(v) == "string" then return v end
  if v ~= v then return "nan" end
  if v == math.floor(v) and math.abs(v) < 1e15 then return string.format("%d", v) end
  return string.format("%.6g", v)
end
local function row(scenario, item, golden, now, diff, bound, verdict)
  print(string.format("%-22s %-36s %13s %13s %11s %11s  %s", scenario, item, fmt(golden), fmt(now), fmt(diff),
                      fmt(bound), verdict))
end

-- Compare one scenario's run (its directory) with the golden; returns the failures
-- (a list of strings) and the rows of the report's table.
local function check(s, dir, gold)
  local failures, rows = {}, {}
  local function add(item, golden, now, diff, bound, ok, note)
    local verdict = ok == nil and "info" or (ok and "pass" or "FAIL")
    if ok == false then failures[#failures + 1] = item .. (note and (": " .. note) or "") end
    rows[#rows + 1] = {item, golden, now, diff, bound, verdict, note}
    if not opt.quiet or ok == false then row(s.name, item, golden, now, diff, bound, verdict .. (note and ("  " .. note) or "")) end
  end
  local now_list, now_by = metrics.read(dir .. "/" .. s.metrics)
  if not now_list then
    add("metrics", nil, nil, nil, nil, false, "the run wrote no metrics (" .. tostring(now_by) .. ")")
    return failures, rows
  end
  for _, g in ipairs(gold.metrics) do
    local n = now_by[g.name]
    if g.kind == "timing" then
      add(g.name, g.value, n and n.value, nil, nil, nil, g.unit ~= "" and g.unit or nil)
    elseif not n then
      add(g.name, g.value, nil, nil, nil, false, "missing from the run")
    else
      local rule = compare.rule_for(s.metric_tolerances, g.name)
      local ok, d, bound = compare.metric(g.value, n.value, rule)
      add(g.name, g.value, n.value, d, bound, ok)
    end
  end
  local golden_names = {}
  for _, g in ipairs(gold.metrics) do golden_names[g.name] = true end
  for _, n in ipairs(now_list) do
    if not golden_names[n.name] and n.kind ~= "timing" then
      add(n.name, nil, n.value, nil, nil, false, "not in the golden: review it, then --update")
    end
  end
  if s.trace then
    local trace, why = compare.read_csv(dir .. "/" .. s.trace.file)
    if not trace then
      add("trace", nil, nil, nil, nil, false, why)
    elseif gold.every ~= s.trace.every or gold.warp ~= s.trace.warp then
      add("trace", nil, nil, nil, nil, false, string.format("the golden was written with every %s, warp %s; the " ..
          "scenario declares %d, %d: --update", tostring(gold.every), tostring(gold.warp), s.trace.every, s.trace.warp))
    else
      for _, column in ipairs(s.trace.signals) do
        local tube = gold.tubes[column]
        if not tube then
          add(column, nil, nil, nil, nil, false, "not in the golden: --update")
        else
          local r = compare.signal(tube, trace, column, compare.rule_for(s.signal_tolerances, column))
          local note = r.error or (not r.passed and r.worst_tick and
                                   string.format("outside the tube by %.3g at t = %.4f s (largest |now - golden| " ..
                                                 "on the grid %.3g)", r.worst, r.worst_tick * 1e-4, r.max_diff))
          -- a trace's row: its scale (compare.scale), the largest distance outside
          -- the golden's tube (0 inside it), the tube's allowance
          add(column, r.scale and string.format("~%.4g", r.scale), "trace", r.worst, r.tol, r.passed, note or nil)
        end
      end
    end
  end
  return failures, rows
end

-- A PNG overlaying golden and now for the scenario's signals, with their difference.
local function plot(s, dir)
  if not s.trace then return nil end
  local png = report_dir .. "/" .. s.name .. ".png"
  local words = {"/usr/bin/python3", "scripts/regress/plot_compare.py", golden_io.trace_path(s.name),
                 dir .. "/" .. s.trace.file, png, s.name}
  for _, c in ipairs(s.trace.signals) do words[#words + 1] = c end
  if os_util.run(words, " > /dev/null") then return png end
  io.stderr:write("warning: the report plot " .. png .. " was not made (" .. os_util.command(words) .. ")\n")
  return nil
end

local summary, any_failed = {}, false
print(string.format("%-22s %-36s %13s %13s %11s %11s  %s", "scenario", "metric / signal", "golden", "now",
                    "difference", "tolerance", "result"))
for _, s in ipairs(selected) do
  local dir = opt.out .. "/" .. s.name
  os_util.run({"rm", "-rf", "--", dir})
  os_util.mkdir(dir)
  local words = {sotvsa}
  for i, w in ipairs(s.command) do words[#words + 1] = (w == "$out") and dir or w end
  local started = wall()
  local ran = os_util.run(words, " > " .. os_util.quote(dir .. "/log.txt") .. " 2>&1")
  local seconds = wall() - started
  local entry = {name = s.name, seconds = seconds, failures = {}, rows = {}}
  if not ran then
    entry.failures[#entry.failures + 1] = "the scenario's script failed (" .. dir .. "/log.txt)"
    row(s.name, "script", nil, nil, nil, nil, "FAIL  exit status non-zero, see " .. dir .. "/log.txt")
    local log = io.open(dir .. "/log.txt")
    if log then
      local lines = {}
      for l in log:lines() do lines[#lines + 1] = l end
      log:close()
      for k = math.max(1, #lines - 5), #lines do print("    | " .. lines[k]) end
    end
  end
  local old = golden_io.read(s)
  if opt.update and not ran then
    -- a failed run's figures and traces are not a reference
    row(s.name, "golden", nil, nil, nil, nil, "FAIL  not updated: the script failed")
  elseif opt.update then
    if old then print(string.format("-- %s: what moved against the old golden", s.name)) end
    local moved = old and check(s, dir, old) or {}
    local how, why = golden_io.write(s, dir, provenance)
    if not how then
      entry.failures[#entry.failures + 1] = why
      row(s.name, "golden", nil, nil, nil, nil, "FAIL  " .. why)
    elseif how == "unchanged" then
      print(string.format("-- %s: golden unchanged (every figure and trace value the same)", s.name))
    elseif old then
      print(string.format("-- %s: golden rewritten (%d items beyond their tolerance; the rest within it)", s.name,
                          #moved))
    else
      print(string.format("-- %s: golden written", s.name))
    end
  elseif not old then
    entry.failures[#entry.failures + 1] = "no golden"
    row(s.name, "golden", nil, nil, nil, nil, "FAIL  none in " .. golden_io.dir(s.name) .. ": run with --update")
  else
    local failures, rows = check(s, dir, old)
    for _, f in ipairs(failures) do entry.failures[#entry.failures + 1] = f end
    entry.rows = rows
  end
  entry.passed = #entry.failures == 0
  if (not entry.passed or opt.plot) and not opt.update and old then entry.png = plot(s, dir) end
  any_failed = any_failed or not entry.passed
  summary[#summary + 1] = entry
  print(string.format("== %s: %s (%.1f s)%s", s.name, entry.passed and "pass" or "FAIL", seconds,
                      entry.passed and "" or ("  " .. #entry.failures .. " failed")))
end

golden_io.write_report(report_dir, summary, provenance)
if opt.update and not opt.golden and not os_util.run({sotvsa, "scripts/regress/results.lua"}) then
  io.stderr:write("warning: docs/results.md was not rendered from the new goldens (scripts/regress/results.lua failed)\n")
  any_failed = true
end
print(string.format("\n%d scenarios, %d failed; report: %s/index.html", #summary,
                    (function() local n = 0; for _, e in ipairs(summary) do if not e.passed then n = n + 1 end end; return n end)(),
                    report_dir))
if any_failed then fail("regression runs failed") end
