-- lcm.lua: one-line streaming from the sotvsa shell, on top of the lcm plugin's entities.
--
--   local lcm = dofile("scripts/lcm/lcm.lua")
--   lcm.publish(knee.tau, "KNEE_TAU")                 -- watch it in lcm-spy
--   lcm.publish(knee.tau, "KNEE_TAU", {divisor = 10}) -- at 1 kHz
--   local tau = lcm.subscribe("KNEE_TAU", {size = 1, timeout = 500, safe = {0}})
--   plug(tau.out, other.u)                            -- tau.timed_out: the watchdog
--   lcm.record(knee.tau, "KNEE_TAU", "run.lcmlog")    -- an LCM log of graph time
--   lcm.replay("run.lcmlog")                          -- back onto the bus, on the graph clock
--
-- The helpers create the entities once and reuse them: one publisher per (url,
-- divisor), one logger per file. Options are entity parameters (see help(entity)); `url`
-- defaults to lcm.url, then $LCM_DEFAULT_URL, then udpm://239.255.76.67:7667?ttl=0.
load_plugin("lcm")

local lcm = {url = nil, prefix = "lcm"}

local function path_of(signal)
  if type(signal) == "string" then return signal end
  return signal.path
end

local function exists(name)
  for _, e in ipairs(entities()) do
    if e == name then return true end
  end
  return false
end

-- A name unique in the graph: prefix_stem, prefix_stem_2, ...
local function fresh_name(stem)
  local base = (lcm.prefix .. "_" .. stem):gsub("[^%w_]", "_")
  local name, i = base, 1
  while exists(name) do
    i = i + 1
    name = base .. "_" .. i
  end
  return name
end

local function with_url(opts)
  local params = {}
  for k, v in pairs(opts or {}) do
    if k ~= "name" then params[k] = v end
  end
  if params.url == nil and lcm.url ~= nil then params.url = lcm.url end
  return params
end

local publishers = {}  -- "url|divisor" -> entity name

-- The publisher for these options (created on first use).
function lcm.publisher(opts)
  local params = with_url(opts)
  local key = tostring(params.url or "") .. "|" .. tostring(params.divisor or 1)
  local name = publishers[key]
  if name == nil or not exists(name) then
    name = opts and opts.name or fresh_name("pub")
    new("LcmPublisher", name, params)
    publishers[key] = name
  end
  return get(name)
end

-- Publish a signal (proxy or "entity.signal") on a channel; returns the publisher.
function lcm.publish(signal, channel, opts)
  local pub = lcm.publisher(opts)
  pub:publish(path_of(signal), channel or path_of(signal):upper():gsub("%.", "_"))
  return pub
end

function lcm.publish_joint_references(tau_ref, stiffness_ref, channel, opts)
  local pub = lcm.publisher(opts)
  pub:publish_joint_references(path_of(tau_ref), path_of(stiffness_ref), channel)
  return pub
end

function lcm.publish_joint_state(q, dq, tau, stiffness, channel, opts)
  local pub = lcm.publisher(opts)
  pub:publish_joint_state(path_of(q), path_of(dq), path_of(tau), path_of(stiffness), channel)
  return pub
end

-- A whole-body robot state (sotvsa.robot_state_t): q, v, contact points, foot wrenches.
function lcm.publish_robot_state(q, v, contact, foot_wrench, channel, opts)
  local pub = lcm.publisher(opts)
  pub:publish_robot_state(path_of(q), path_of(v), path_of(contact), path_of(foot_wrench), channel)
  return pub
end

-- The graph status (rate, deadline misses, drops, errors) every `status_divisor` ticks.
function lcm.status(channel, opts)
  local pub = lcm.publisher(opts)
  pub:publish_status(channel or "SOTVSA_STATUS")
  return pub
end

local subscriber_classes = {
  vector = "LcmSubscriber",
  matrix = "LcmMatrixSubscriber",
  joint_references = "LcmJointReferencesSubscriber",
  joint_state = "LcmJointStateSubscriber",
  robot_state = "LcmRobotStateSubscriber",
}

-- A subscriber entity for a channel. opts.type: "vector" (default), "matrix",
-- "joint_references", "joint_state" or "robot_state"; the other options are its
-- parameters (size, rows, cols, joints, nq, nv, contacts, wrenches, timeout, safe, lower,
-- upper, url).
function lcm.subscribe(channel, opts)
  opts = opts or {}
  local class = subscriber_classes[opts.type or "vector"]
  if class == nil then
    error("lcm.subscribe: type must be vector, matrix, joint_references, joint_state or robot_state, not '" ..
          tostring(opts.type) .. "'", 2)
  end
  local params = with_url(opts)
  params.type = nil
  params.channel = channel
  return new(class, opts.name or fresh_name("sub_" .. channel), params)
end

local loggers = {}  -- file -> entity name

-- Record a signal into an LCM log file (one logger per file, opened on first use).
function lcm.record(signal, channel, file, opts)
  local name = loggers[file]
  if name == nil or not exists(name) then
    name = (opts and opts.name) or fresh_name("log")
    local params = {}
    for k, v in pairs(opts or {}) do
      if k ~= "name" then params[k] = v end
    end
    new("LcmLogger", name, params)
    get(name):open(file)
    loggers[file] = name
  end
  local logger = get(name)
  logger:record(path_of(signal), channel or path_of(signal):upper():gsub("%.", "_"))
  return logger
end

-- Replay an LCM log file onto the bus in step with the graph clock.
function lcm.replay(file, opts)
  local params = with_url(opts)
  params.file = file
  return new("LcmLogPlayer", (opts and opts.name) or fresh_name("replay"), params)
end

return lcm
