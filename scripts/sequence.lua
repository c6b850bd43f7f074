-- Phases as data: a Sequencer entity (entities/std/sequencer.cpp) declared from a table,
-- so that a scenario is a configuration run by one run{} (the phases switch inside the
-- tick: exits tested on the signals at tick t, the next phase's actions seen from t + 1).
--
--   local sequence = dofile("scripts/sequence.lua")
--   local seq = sequence.new("phases", {
--     {"stand", after = 0.3},
--     {"flight",
--      entry = {{sot, "r_sole_active", false},             -- a parameter or input constant
--               {posture, "kp", 400},
--               {plug = {compliance.K, bank.K_ref}},        -- {unplug = bank.K_ref}
--               {call = {path, "segment", sequence.fill({x, y, 0}, {2, robot.com, 2}),
--                        sequence.read(robot.com_velocity), p1, v1, sequence.time(0), sequence.time(0.6)}}},
--      exits = {{when = robot.contacts, sum = true, op = ">", value = 0, min = 0.05},   -- a contact
--               {after = 0.8}}},                            -- or at most 0.8 s; to = "name" (default: next)
--     {"rest"},                                             -- no exit: the final phase
--   })
--   run{seconds = 3}
--   sequence.entered(seq)     --> {stand = tick, flight = tick, rest = tick} (ticks each phase was entered)
--
-- Call arguments: a number, boolean, string or vector as given; sequence.read(s) the value
-- of signal s (sequence.read(s, i): its element i, 0-based) at the tick the transition is
-- decided (the previous phase's last); sequence.time(offset) the time of the phase's first
-- tick plus offset (one tick after the reads: time(-dt()) is theirs); sequence.fill(v,
-- {i, s, j}, ...) the vector v with element i from element j of s, read as above.
-- Sample and hold: {set_from = {target_entity, "input_or_parameter", signal}}.
-- Thresholds: element = i (0-based) or sum = true; op > >= < <= (levels), rises, falls
-- (crossings since the previous tick); min: seconds in the phase before it counts.
local sequence = {}

local function field(x, key)
  local ok, v = pcall(function() return x[key] end)
  if ok then return v end
end
-- A signal or an entity given as itself or by its name: the string that names it (the
-- object's `key` field, "path" or "name"). `expected` says what else was wanted.
local function name_of(x, key, what, expected)
  if type(x) == "string" then return x end
  local n = type(x) == "userdata" and field(x, key)
  if type(n) == "string" then return n end
  error(what .. ": expected " .. expected .. ", got " .. tostring(x), 3)  -- path_of, entity_of: tail calls
end
local function path_of(s, what) return name_of(s, "path", what, "a signal (or its 'entity.signal' path)") end
local function entity_of(e, what) return name_of(e, "name", what, "an entity (or its name)") end

local marker = {}
function sequence.read(signal, index) return {[marker] = "read", signal = signal, index = index} end
function sequence.time(offset) return {[marker] = "time", offset = offset or 0} end
function sequence.fill(vector, ...) return {[marker] = "fill", vector = vector, fills = {...}} end

local function add_argument(seq, a, where)
  local kind = type(a) == "table" and a[marker]
  if kind == "time" then
    seq:arg_time(a.offset)
  elseif kind == "read" then
    if a.index then seq:arg_element(path_of(a.signal, where), a.index) else seq:arg_signal(path_of(a.signal, where)) end
  elseif kind == "fill" then
    seq:arg_vector(a.vector)
    for _, f in ipairs(a.fills) do seq:arg_fill(f[1], path_of(f[2], where), f[3]) end
  elseif type(a) == "number" then
    seq:arg_number(a)
  elseif type(a) == "boolean" then
    seq:arg_bool(a)
  elseif type(a) == "string" then
    seq:arg_string(a)
  elseif type(a) == "table" then
    seq:arg_vector(a)
  else
    error(where .. ": an argument must be a number, boolean, string, vector, sequence.read/time/fill; got " .. type(a), 3)
  end
end

local function add_action(seq, phase, action, where)
  if action.plug then
    seq:plug(phase, path_of(action.plug[1], where), path_of(action.plug[2], where))
  elseif action.unplug then
    seq:unplug(phase, path_of(action.unplug, where))
  elseif action.set_from then
    local f = action.set_from
    seq:set_from(phase, entity_of(f[1], where) .. "." .. tostring(f[2]), path_of(f[3], where))
  elseif action.call then
    local c = action.call
    seq:call(phase, entity_of(c[1], where), c[2])
    for i = 3, #c do add_argument(seq, c[i], where .. " argument " .. (i - 2)) end
  else
    local target = entity_of(action[1], where) .. "." .. tostring(action[2])
    local v = action[3]
    if type(v) == "boolean" then seq:set_bool(phase, target, v)
    elseif type(v) == "number" then seq:set_number(phase, target, v)
    elseif type(v) == "table" then seq:set_vector(phase, target, v)
    else error(where .. ": {entity, name, value} sets a bool, number or vector, got " .. type(v), 3) end
  end
end

local function add_exit(seq, phase, exit, where)
  local to = exit.to or ""
  if exit.when then
    local index = exit.sum and -1 or exit.element
    if index == nil then error(where .. ": give element = i (0-based) or sum = true", 3) end
    seq:exit_when(phase, path_of(exit.when, where), index, exit.op or ">", exit.value or 0, exit.min or 0, to)
  elseif exit.after then
    seq:exit_after(phase, exit.after, to)
  else
    error(where .. ": an exit is {after = seconds} or {when = signal, ...}", 3)
  end
end

-- A Sequencer named `name` with the phases of the list, in order.
function sequence.new(name, phases)
  local seq = new("Sequencer", name)
  for _, p in ipairs(phases) do seq:add_phase(p[1]) end
  for i, p in ipairs(phases) do
    local where = string.format("sequence.new('%s') phase %d '%s'", name, i, tostring(p[1]))
    for j, action in ipairs(p.entry or {}) do add_action(seq, p[1], action, where .. " entry " .. j) end
    for j, exit in ipairs(p.exits or {}) do add_exit(seq, p[1], exit, where .. " exit " .. j) end
    if p.after then seq:exit_after(p[1], p.after, p.to or "") end
  end
  return seq
end

-- The tick each phase was last entered at, by name (nil: not entered).
function sequence.entered(seq)
  local ticks, out, i = seq.entered(now()), {}, 1
  for name in seq:phases():gmatch("%S+") do
    if ticks[i] == ticks[i] then out[name] = math.floor(ticks[i] + 0.5) end  -- NaN: not entered
    i = i + 1
  end
  return out
end

return sequence
