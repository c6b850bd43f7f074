-- One VSA joint in closed loop, built from the vsa plugin's entities:
--
--   reference --tau_ref--> VsaMpc --motor_accel--> VsaSimulator --x, dq, ddq, tau--> VsaMpc
--                                                      ^ tau_ext (on the link), tau_out (at the output)
--
-- The simulator's outputs are its state (the plant after the previous tick), which is
-- the unit delay that makes the loop legal. A TorqueMetrics entity and a tracer record
-- the run. Used by single_actuator.lua; usable from the shell:
--   local joint = dofile("scripts/vsa/joint.lua")
--   local j = joint.build{name = "knee", model = "MACCEPA"}
local joint = {}

load_plugin("std")
load_plugin("vsa")

-- Build the loop. opts: name (prefix), model ("AwAS" | "MACCEPA" | "SEA"), K_ref (nil:
-- free stiffness), w_K, horizon, max_iterations, observer_rate (the MPC's torque-offset
-- observer [1/s], 0 / nil: off; the measured torque is plugged in either way).
function joint.build(opts)
  local n = opts.name
  local sim = new("VsaSimulator", n .. "_sim", {model = opts.model})
  local mpc = new("VsaMpc", n .. "_mpc", {model = opts.model})
  if opts.horizon then mpc.horizon = opts.horizon end
  if opts.max_iterations then mpc.max_iterations = opts.max_iterations end
  if opts.w_K then mpc.w_K = opts.w_K end
  if opts.K_ref then mpc.K_ref = opts.K_ref end
  if opts.observer_rate then mpc.observer_rate = opts.observer_rate end
  plug(sim.x, mpc.x)
  plug(sim.tau, mpc.tau)
  plug(sim.dq, mpc.dq)
  plug(sim.ddq, mpc.ddq)
  plug(mpc.motor_accel, sim.motor_accel)
  local metrics = new("TorqueMetrics", n .. "_metrics")
  plug(sim.tau, metrics.out)
  plug(mpc.iterations, metrics.iterations)
  plug(mpc.solve_us, metrics.solve_us)
  plug(mpc.fault, metrics.fault)
  sink(mpc.motor_accel)
  return {name = n, sim = sim, mpc = mpc, metrics = metrics}
end

-- Plug a reference output into the MPC and the metrics.
function joint.reference(j, signal)
  plug(signal, j.mpc.tau_ref)
  plug(signal, j.metrics.ref)
end

-- Remove every entity of the joint (to build the next scenario in the same graph).
function joint.remove(j, extra)
  for _, e in ipairs({j.sim, j.mpc, j.metrics}) do delete(e) end
  for _, e in ipairs(extra or {}) do delete(e) end
end

return joint
