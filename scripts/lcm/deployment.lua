-- The two halves of the two-process deployment, shared by the scripts that run them
-- together (single_process.lua) or apart over LCM (joint_stage.lua, references.lua):
--
--   references ---tau_ref, stiffness_ref---> joint stage (per joint: VsaMpc + VsaSimulator)
--        ^                                          |
--        +------------ q, dq, tau, stiffness -------+
--
-- Two joints, an AwAS hip and a MACCEPA knee. Until the whole-body stage exists the
-- references are the scenario generators: a smooth cubic torque step per joint and the
-- joints' rest stiffness as a constant stiffness reference.
local joint = dofile("scripts/vsa/joint.lua")

local d = {}
-- tau_max and K bound what a subscriber accepts from the other process: a message
-- beyond them is rejected, counted and reported (last_rejection), never tracked (a
-- 1e6 N m reference was). tau_max is this deployment's torque budget (the references
-- reach 5 and 3 N m); K is the actuator's stiffness range, K(0, x2) over x2's range
-- (VsaSimulator at x2_min and x2_max).
d.joints = {
  {name = "hip", model = "AwAS", from = 0, to = 5, t0 = 0.05, t1 = 0.15, tau_max = 50, K = {80, 2000}},
  {name = "knee", model = "MACCEPA", from = 0, to = -3, t0 = 0.10, t1 = 0.20, tau_max = 50, K = {0, 470.6}},
}
d.channels = {references = "SOTVSA_JOINT_REFERENCES", state = "SOTVSA_JOINT_STATE"}

-- A deployment script's arguments, [csv] [seconds] (the script's defaults given), and the
-- deployment's base rate (10 kHz).
function d.script_arguments(default_csv, default_seconds)
  dt(1e-4)
  return arg and arg[1] or default_csv, tonumber(arg and arg[2]) or default_seconds
end

-- Bounds of a subscriber, flattened as its message: for each field in order (a function
-- of the joint giving {lower, upper}), every joint.
local function bounds(fields)
  local lower, upper = {}, {}
  for _, field in ipairs(fields) do
    for _, j in ipairs(d.joints) do
      local b = field(j)
      lower[#lower + 1], upper[#upper + 1] = b[1], b[2]
    end
  end
  return lower, upper
end

-- The joint stage's subscriber of the references (tau_ref, then stiffness_ref), with its
-- bounds and watchdog: after timeout ticks without an accepted message it holds `safe`.
function d.subscribe_references(lcm, opts)
  local lower, upper = bounds{function(j) return {-j.tau_max, j.tau_max} end, function(j) return j.K end}
  local params = {type = "joint_references", joints = #d.joints, lower = lower, upper = upper}
  for k, v in pairs(opts or {}) do params[k] = v end
  return lcm.subscribe(d.channels.references, params)
end

-- The reference sender's subscriber of the measured state (q, dq, tau, stiffness): a
-- measurement outside what the joints can do is a broken message.
function d.subscribe_state(lcm, opts)
  local lower, upper = bounds{
    function() return {-math.pi, math.pi} end,             -- q [rad]
    function() return {-100, 100} end,                     -- dq [rad/s]
    function(j) return {-2 * j.tau_max, 2 * j.tau_max} end,  -- tau: a transient beyond the budget
    function(j) return {0, 2 * j.K[2]} end,                -- stiffness: deflected springs stiffen
  }
  local params = {type = "joint_state", joints = #d.joints, lower = lower, upper = upper}
  for k, v in pairs(opts or {}) do params[k] = v end
  return lcm.subscribe(d.channels.state, params)
end

-- The stiffness of a joint at rest (mid-range x2), read from a simulator.
local function rest_stiffness(model)
  local probe = new("VsaSimulator", "probe_" .. model, {model = model})
  local k = probe.K(now())[1]
  delete(probe)
  return k
end

-- Concatenate vector signals into one (a chain of Concatenation entities).
local function concat(name, signals)
  local out = signals[1]
  for i = 2, #signals do
    local c = new("Concatenation", name .. "_" .. i)
    plug(out, c.a)
    plug(signals[i], c.b)
    out = c.out
  end
  return out
end

-- The reference generators: returns the tau_ref and stiffness_ref vectors (one element
-- per joint).
function d.references()
  local taus, stiff = {}, {}
  for _, j in ipairs(d.joints) do
    local p = new("Polynomial", "ref_" .. j.name)
    p:cubic(j.from, j.to, j.t0, j.t1)
    taus[#taus + 1] = p.out
    stiff[#stiff + 1] = rest_stiffness(j.model)
  end
  local k = new("Constant", "stiffness_ref", {value = stiff})
  return concat("tau_ref", taus), k.out
end

-- The joint stage fed by two vector signals; returns its measured state as vectors
-- {q, dq, tau, stiffness} and the joints.
function d.joint_stage(tau_ref, stiffness_ref)
  local q, dq, tau, K, built = {}, {}, {}, {}, {}
  for i, j in ipairs(d.joints) do
    local b = joint.build{name = j.name, model = j.model}
    local sel_tau = new("Selection", j.name .. "_tau_ref", {start = i - 1, length = 1})
    local sel_k = new("Selection", j.name .. "_K_ref", {start = i - 1, length = 1})
    plug(tau_ref, sel_tau.u)
    plug(stiffness_ref, sel_k.u)
    joint.reference(b, sel_tau.out)
    plug(sel_k.out, b.mpc.K_ref)
    q[i], dq[i], tau[i], K[i] = b.sim.q, b.sim.dq, b.sim.tau, b.sim.K
    built[i] = b
  end
  return {q = concat("q", q), dq = concat("dq", dq), tau = concat("tau", tau), stiffness = concat("K", K),
          joints = built}
end

return d
