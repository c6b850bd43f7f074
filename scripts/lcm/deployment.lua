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
d.joints = {
  {name = "hip", model = "AwAS", from = 0, to = 5, t0 = 0.05, t1 = 0.15},
  {name = "knee", model = "MACCEPA", from = 0, to = -3, t0 = 0.10, t1 = 0.20},
}
d.channels = {references = "SOTVSA_JOINT_REFERENCES", state = "SOTVSA_JOINT_STATE"}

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
