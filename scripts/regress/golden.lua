-- The goldens of the regression runs, in tests/regress/golden/<scenario>/:
--   metrics.csv      the scenario's figures as the run wrote them (scripts/metrics.lua)
--   trace.csv        chosen signals every `every` ticks: tick, then per signal its value
--                    and, when the scenario allows a time warp, the tube's lo and hi
--                    (min and max over the ticks within `warp`, from the full-rate trace)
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

-- The golden of scenario s, or nil when there is none.
function golden.read(s)
  local list = metrics.read(golden.dir(s.name) .. "/metrics.csv")
  if not list then return nil end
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
      if name ~= "tick" and not name:match(":lo$") and not name:match(":hi$") then
        local vi, li, hi = t.index[name], t.index[name .. ":lo"], t.index[name .. ":hi"]
        local tube = {ticks = {}, value = {}, lo = {}, hi = {}}
        for k, r in ipairs(t.rows) do
          tube.ticks[k], tube.value[k] = r[ti], r[vi]
          tube.lo[k], tube.hi[k] = li and r[li] or r[vi], hi and r[hi] or r[vi]
        end
        g.tubes[name] = tube
      end
    end
  end
  return g
end

-- A traced value in the golden: ten significant digits (5e-11 relative, far below every
-- tolerance) keep the goldens small; the metrics keep every digit.
local function trace_number(v)
  if v ~= v or v == math.huge or v == -math.huge then return metrics.format(v) end
  return string.format("%.10g", v)
end

-- Write the golden of scenario s from its run in `dir`. Returns true, or false and why.
function golden.write(s, dir, provenance)
  local list, why = metrics.read(dir .. "/" .. s.metrics)
  if not list then return false, "the run wrote no metrics: " .. tostring(why) end
  local gdir = golden.dir(s.name)
  os_util.mkdir(gdir)
  local src = assert(io.open(dir .. "/" .. s.metrics, "rb"))
  local text = src:read("a")
  src:close()
  local dst = assert(io.open(gdir .. "/metrics.csv", "wb"))
  dst:write(text)
  dst:close()
  if s.trace then
    local trace, err = compare.read_csv(dir .. "/" .. s.trace.file)
    if not trace then return false, err end
    local tubes, header = {}, {"tick"}
    for _, c in ipairs(s.trace.signals) do
      local tube, e = compare.tube(trace, c, s.trace.every, s.trace.warp)
      if not tube then return false, s.trace.file .. ": " .. e end
      tubes[#tubes + 1] = tube
      header[#header + 1] = c
      if s.trace.warp > 0 then
        header[#header + 1] = c .. ":lo"
        header[#header + 1] = c .. ":hi"
      end
    end
    local out = assert(io.open(golden.trace_path(s.name), "w"))
    out:write(table.concat(header, ","), "\n")
    for k = 1, #tubes[1].ticks do
      local r = {string.format("%d", tubes[1].ticks[k])}
      for _, tube in ipairs(tubes) do
        r[#r + 1] = trace_number(tube.value[k])
        if s.trace.warp > 0 then
          r[#r + 1] = trace_number(tube.lo[k])
          r[#r + 1] = trace_number(tube.hi[k])
        end
      end
      out:write(table.concat(r, ","), "\n")
    end
    out:close()
  else
    os.remove(golden.trace_path(s.name))
  end
  local pf = assert(io.open(gdir .. "/provenance.txt", "w"))
  pf:write("# how this golden was made (scripts/regress/run.lua --update)\n")
  pf:write("scenario: ", s.name, "\n")
  pf:write("command: ", table.concat(s.command, " "), "\n")
  for _, kv in ipairs(provenance) do pf:write(kv[1], ": ", kv[2], "\n") end
  pf:write("layout: ", s.layout or "one thread at the base rate", "\n")
  if s.trace then
    pf:write("trace_every: ", s.trace.every, "\n")
    pf:write("trace_warp: ", s.trace.warp, "\n")
  end
  pf:close()
  return true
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
