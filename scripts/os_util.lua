-- Shell commands from the scenario scripts, with every argument quoted for /bin/sh: an
-- output directory may contain spaces, quotes or '$' (a path pasted into os.execute
-- unquoted ran as several words). A failed command is reported with the command itself.
-- And the one way the scripts read a whole file.
--
--   local os_util = dofile("scripts/os_util.lua")
--   os_util.mkdir(out)                                  -- raises if it cannot
--   local text = os_util.read_file(path)                -- nil (and why) if it cannot
--   local minor, major = os_util.page_faults()          -- this process's so far (Linux)
--   if not os_util.plot(csv, png, title, {"a[0],b[0]=label"}) then ... end
--                                      -- false (and why) if the PNG was not made
local os_util = {}

-- s as one /bin/sh word: single quotes, each ' written as '\''.
function os_util.quote(s)
  return "'" .. tostring(s):gsub("'", [['\'']]) .. "'"
end

-- The words quoted and joined into one command line.
function os_util.command(words)
  local quoted = {}
  for i, w in ipairs(words) do quoted[i] = os_util.quote(w) end
  return table.concat(quoted, " ")
end

-- Run the words as a command; true if it exited with status 0, else false and how it
-- ended ("exit status 1", "killed by signal 9"). A command killed by SIGINT or SIGTERM
-- (Ctrl-C reaches the whole foreground group) is an error: the user asked to stop, so the
-- script stops instead of carrying on as if it had only failed.
function os_util.run(words, suffix)
  local ok, how, code = os.execute(os_util.command(words) .. (suffix or ""))
  if how == "signal" and (code == 2 or code == 15) then
    error("interrupted: " .. os_util.command(words) .. " was stopped by signal " .. code, 2)
  end
  if ok == true then return true end
  -- /bin/sh reports a child killed by signal n as exit status 128 + n
  if how == "exit" and code > 128 then how, code = "signal", code - 128 end
  return false, how == "signal" and ("killed by signal " .. tostring(code)) or ("exit status " .. tostring(code))
end

-- The whole content of a file (bytes as they are), or nil and io.open's reason.
function os_util.read_file(path)
  local f, why = io.open(path, "rb")
  if not f then return nil, why end
  local text = f:read("a")
  f:close()
  return text
end

-- Minor and major page faults so far, from /proc/self/stat (the process) or a
-- /proc/self/task/<tid>/stat (one thread): fields 10 and 12, counted after the
-- parenthesised command name. nil where /proc cannot be read.
function os_util.page_faults(stat_path)
  local text = os_util.read_file(stat_path or "/proc/self/stat")
  if not text then return nil end
  local fields = {}
  for w in text:match("%) (.*)"):gmatch("%S+") do fields[#fields + 1] = w end
  return tonumber(fields[8]), tonumber(fields[10])  -- state is field 3
end

-- Create a directory and its parents; an error that names it if that fails.
function os_util.mkdir(path)
  if not os_util.run({"mkdir", "-p", "--", path}) then
    error("cannot create the output directory " .. os_util.quote(path) ..
          ": check that its parent is writable", 2)
  end
end

-- Plot columns of a trace CSV into a PNG with scripts/plot_csv.py: one panel per entry of
-- `panels`, "column,column,...=axis label". Returns true if the PNG was made, else false
-- and why, after a warning: the trace and the metrics are already written, so a caller
-- decides whether a missing plot fails its run (and must not say it wrote the PNG).
function os_util.plot(csv, png, title, panels)
  local words = {"/usr/bin/python3", "scripts/plot_csv.py", csv, png, title}
  for _, p in ipairs(panels) do words[#words + 1] = p end
  local ok, how = os_util.run(words, " > /dev/null")
  if ok then  -- a plotter that exits 0 without the file is no success either
    local f = io.open(png, "rb")
    local size = f and f:seek("end") or 0
    if f then f:close() end
    if size == 0 then ok, how = false, "it exited 0 but wrote no " .. png end
  end
  if not ok then
    local why = "the plot " .. png .. " was not made (" .. os_util.command(words) .. ": " .. how .. ")"
    io.stderr:write("warning: " .. why .. "; the trace " .. csv .. " is complete\n")
    return false, why
  end
  return true
end

return os_util
