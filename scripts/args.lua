-- Positional command-line arguments of the scenario scripts, read from the script's `arg`
-- table: a wrong value is an error that names the argument, the value and the usage line.
--
--   local usage = "usage: sotvsa scripts/x.lua [out_dir] [seconds]"
--   local args = dofile("scripts/args.lua").of(arg, usage)
--   local out = args.string(1, "out")                  -- arg[1], or "out" when absent
--   local seconds = args.number(2, 1.0, "seconds")     -- tonumber(arg[2]), or 1.0
--   args.fail("seconds must be > 0, got %g", seconds)  -- raises with the usage appended
local M = {}

function M.of(argv, usage)
  local a = {}
  function a.string(i, default)
    return argv and argv[i] or default
  end
  function a.number(i, default, what)
    if not (argv and argv[i]) then return default end
    local v = tonumber(argv[i])
    if not v then a.fail("%s must be a number, got '%s'.", what, argv[i]) end
    return v
  end
  function a.fail(format, ...)
    error(string.format(format, ...) .. " " .. usage, 0)
  end
  return a
end

return M
