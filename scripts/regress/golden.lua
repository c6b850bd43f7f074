-- The goldens of the regression runs, in tests/regress/golden/<scenario>/:
--   metrics.csv      the scenario's figures as the run wrote them (scripts/metrics.lua)
--   trace.csv        chosen signals every `every` ticks: tick, then per signal its value,
--                    its point tube (lo, hi: min and max within `warp` ticks) and its cell
--                    tube (cell_lo, cell_hi: min and max over the grid point's cell
--                    widened by `warp`), from the scenario's trace file
--   provenance.txt   what made them: commit, compiler, flags, Eigen, the CPU and its SIMD
--                    dispatch, the graph's layout, and the trace's every and warp
-- and the report page. Used by scripts/regress/run.lua.
local compare = dofile("scripts/regress/compare.lua")
local metrics = dofile("scripts/metrics.lua")
local os_util = dofile("scripts/os_util.lua")

local golden = {}
golden.root = "tests/regress/golden"

function golden.dir(name) return golden.root .. "/" .. name end
function golden.trace_path(name) return golden.dir(name) .. "/trace.csv" end

-- Where this run's numbers come from: the build (build_info.lua, written by CMake next
-- to the binary's directory), the commit, the CPU and the lockstep kernel it dispatches to.
function golden.provenance(sotvsa, shell_out)
  local p = {}
  local bin_dir = sotvsa:match("^(.*)/[^/]*$") or "."
  local info_path = bin_dir .. "/../build_info.lua"
  local ok, info = pcall(dofile, info_path)
  if not ok then info = {} end
  local commit = shell_out("git rev-parse --short=12 HEAD")
  if commit == "" then commit = "unknown (not a git checkout)" end
  if shell_out("git status --porcelain --untracked-files=no") ~= "" then commit = commit .. " + uncommitted changes" end
  p[#p + 1] = {"commit", commit}
  p[#p + 1] = {"date", shell_out("date -u +%Y-%m-%dT%H:%MZ")}
  p[#p + 1] = {"cpu", shell_out("sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1")}
  p[#p + 1] = {"simd", shell_out(os_util.command({sotvsa, "-e",
      'load_plugin("vsa"); print(new("VsaMpcBank", "b", {models = "AwAS"}):layout())'})):match("%((.-)%)") or "unknown"}
  p[#p + 1] = {"SOTVSA_SIMD", os.getenv("SOTVSA_SIMD") or "(unset)"}
  p[#p + 1] = {"compiler", info.compiler or "unknown (no " .. info_path .. ")"}
  p[#p + 1] = {"build_type", info.build_type or "unknown"}
  p[#p + 1] = {"flags", info.flags or "unknown"}
  p[#p + 1] = {"eigen", info.eigen or "unknown"}
  p[#p + 1] = {"lua", _VERSION}
  return p
end

local kBounds = {"lo", "hi", "cell_lo", "cell_hi"}  -- a signal's columns after its value

-- A traced value in the golden: ten significant digits (5e-11 relative, far below every
-- tolerance) keep the goldens small; the metrics keep every digit.
local function trace_number(v)
  if v ~= v or v == math.huge or v == -math.huge then return metrics.format(v) end
  return string.format("%.10g", v)
end

-- The golden of scenario s, or nil (and why) when there is none.
function golden.read(s)
  local list, why = metrics.read(golden.dir(s.name) .. "/metrics.csv")
  if not list then return nil, why end
  local g = {metrics = list, tubes = {}}
  local f = io.open(golden.dir(s.name) .. "/provenance.txt")
  if f then
    for line in f:lines() do
      local k, v = line:match("^([%w_]+): (.*)$")
      if k == "trace_every" or k == "trace_warp" then g[k:sub(7)] = tonumber(v) end
    end
    f:close()
  end
  local t = compare.read_csv(golden.trace_path(s.name))
  if t then
    local ti = t.index["tick"]
    for _, name in ipairs(t.columns) do
      if name ~= "tick" and not name:find(":", 1, true) then
        local tube = {ticks = {}, value = {}}
        for _, b in ipairs(kBounds) do tube[b] = {} end
        for k, r in ipairs(t.rows) do
          tube.ticks[k], tube.value[k] = r[ti], r[t.index[name]]
          for _, b in ipairs(kBounds) do
            local bi = t.index[name .. ":" .. b]
            tube[b][k] = bi and r[bi] or r[t.index[name]]
          end
        end
        g.tubes[name] = tube
      end
    end
  end
  return g
end

local function write_file(path, text)
  local f, why = io.open(path, "wb")
  if not f then error("cannot write " .. path .. ": " .. tostring(why), 0) end
  f:write(text)
  f:close()
end

-- The result rows of a metrics file's text (timing rows and their values aside).
local function results_only(text)
  local kept = {}
  for line in (text or ""):gmatch("[^\n]+") do
    if not line:match("^[^,]*,[^,]*,[^,]*,timing,") then kept[#kept + 1] = line end
  end
  return table.concat(kept, "\n")
end

-- The golden trace's text for scenario s from its run's trace: per signal its value and
-- its tube's bounds, on the grid. Returns the text, or nil and why.
local function trace_text(s, dir)
  local trace, err = compare.read_csv(dir .. "/" .. s.trace.file)
  if not trace then return nil, err end
  local tubes, header = {}, {"tick"}
  for _, c in ipairs(s.trace.signals) do
    local tube, e = compare.tube(trace, c, s.trace.every, s.trace.warp)
    if not tube then return nil, s.trace.file .. ", " .. c .. ": " .. e end
    tubes[#tubes + 1] = tube
    header[#header + 1] = c
    for _, b in ipairs(kBounds) do header[#header + 1] = c .. ":" .. b end
  end
  local lines = {table.concat(header, ",")}
  for k = 1, #tubes[1].ticks do
    local r = {string.format("%d", tubes[1].ticks[k])}
    for _, tube in ipairs(tubes) do
      r[#r + 1] = trace_number(tube.value[k])
      for _, b in ipairs(kBounds) do r[#r + 1] = trace_number(tube[b][k]) end
    end
    lines[#lines + 1] = table.concat(r, ",")
  end
  return table.concat(lines, "\n") .. "\n"
end

-- Write the golden of scenario s from its run in `dir`. Returns "written", "unchanged"
-- (every result and trace value the same as the golden's: nothing is rewritten, not even
-- the timing rows or the provenance), or nil and why.
function golden.write(s, dir, provenance)
  local list, why = metrics.read(dir .. "/" .. s.metrics)
  if not list then return nil, "the run wrote no readable metrics: " .. tostring(why) end
  local gdir = golden.dir(s.name)
  local metrics_text = os_util.read_file(dir .. "/" .. s.metrics)
  local trace
  if s.trace then
    local err
    trace, err = trace_text(s, dir)
    if not trace then return nil, err end
  end
  if results_only(os_util.read_file(gdir .. "/metrics.csv")) == results_only(metrics_text) and
     os_util.read_file(golden.trace_path(s.name)) == trace then
    return "unchanged"
  end
  os_util.mkdir(gdir)
  write_file(gdir .. "/metrics.csv", metrics_text)
  if trace then write_file(golden.trace_path(s.name), trace) else os.remove(golden.trace_path(s.name)) end
  local p = {"# how this golden was made (scripts/regress/run.lua --update)",
             "scenario: " .. s.name, "command: " .. table.concat(s.command, " ")}
  for _, kv in ipairs(provenance) do p[#p + 1] = kv[1] .. ": " .. kv[2] end
  p[#p + 1] = "layout: " .. (s.layout or "one thread at the base rate")
  if s.trace then
    p[#p + 1] = "trace_every: " .. s.trace.every
    p[#p + 1] = "trace_warp: " .. s.trace.warp
  end
  write_file(gdir .. "/provenance.txt", table.concat(p, "\n") .. "\n")
  return "written"
end

local function html_escape(s)
  return (tostring(s):gsub("&", "&amp;"):gsub("<", "&lt;"):gsub(">", "&gt;"))
end

-- index.html: each scenario's verdict, its failures, its table, its plot if made.
function golden.write_report(dir, summary, provenance)
  local f = io.open(dir .. "/index.html", "w")
  if not f then
    io.stderr:write("warning: cannot write the report " .. dir .. "/index.html\n")
    return
  end
  f:write("<!doctype html><meta charset=utf-8><title>sot-vsa regression runs</title>\n",
          "<style>body{font-family:sans-serif} td,th{padding:2px 8px;text-align:right} td:first-child{text-align:left}",
          " .FAIL{color:#b00;font-weight:bold} .pass{color:#070}</style>\n<h1>Regression runs</h1>\n<p>")
  for _, kv in ipairs(provenance) do f:write(html_escape(kv[1]), ": ", html_escape(kv[2]), "<br>\n") end
  f:write("</p>\n<table><tr><th>scenario</th><th>result</th><th>seconds</th><th>failures</th></tr>\n")
  for _, e in ipairs(summary) do
    local v = e.passed and "pass" or "FAIL"
    f:write(string.format("<tr><td><a href='#%s'>%s</a></td><td class=%s>%s</td><td>%.1f</td><td>%s</td></tr>\n",
                          e.name, e.name, v, v, e.seconds, html_escape(table.concat(e.failures, "; "))))
  end
  f:write("</table>\n")
  for _, e in ipairs(summary) do
    f:write(string.format("<h2 id='%s'>%s</h2>\n", e.name, e.name))
    if e.png then f:write(string.format("<img src='%s' width=900><br>\n", e.png:match("[^/]+$"))) end
    f:write("<table><tr><th>metric / signal</th><th>golden</th><th>now</th><th>difference</th><th>tolerance</th>",
            "<th>result</th></tr>\n")
    for _, r in ipairs(e.rows) do
      local cells = {}
      for k = 2, 5 do cells[#cells + 1] = r[k] == nil and "-" or (type(r[k]) == "string" and html_escape(r[k]) or string.format("%.6g", r[k])) end
      f:write(string.format("<tr><td>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td><td class=%s>%s%s</td></tr>\n",
                            html_escape(r[1]), cells[1], cells[2], cells[3], cells[4], r[6], r[6],
                            r[7] and (" " .. html_escape(r[7])) or ""))
    end
    f:write("</table>\n")
  end
  f:close()
end

return golden
