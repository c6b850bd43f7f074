-- The HRP-2-sized humanoid of scripts/models/hrp2_vsa.urdf as the whole-body scripts use
-- it: its actuated joints in the URDF's order, which actuator drives each, and joint PD
-- gains sized from the joint-space inertia at half-sitting.
--
--   local hrp2 = dofile("scripts/wholebody/hrp2.lua"); hrp2.load_plugins()
--   hrp2.joints[a], hrp2.actuator(name), hrp2.gains(M, dt) -> kp, kd_settle, kd_vsa
--   hrp2.joint_pd(robot, q_ref, kp, kd) -> pd (pd.out: tau = Kp (q_ref - q) - Kd q'; pd.kd)
--   hrp2.settle(frames) -> robot, model, q_ref, pd (the robot landed on a joint PD, 1 s)
--   hrp2.whole_body_stage(robot, model) -> sot (both soles as supports, model follows robot)
--   hrp2.feature(robot, name, kind, kp, kd) -> a TaskFeature on the robot's velocity
--   hrp2.add_task(sot, feature, name, rows) (J, drift, ddx_ref plugged into sot's task)
--   hrp2.posture_task(robot, model, sot, q_ref) -> the joints toward q_ref, lowest level
--   hrp2.joint_stage(robot, tau_ref, seconds[, {hold = "first_order"}]) -> stage (a VsaMpcBank + a VsaActuatorArray)
--   hrp2.joint_metrics(metrics_bank, i) -> joint i's figures (stage.metrics[i + 1]: errors, solver, ...)
--   hrp2.tracking(stage, t0, t1) -> RMS, worst joint and its RMS, iterations, faults
local hrp2 = {urdf = "scripts/models/hrp2_vsa.urdf"}

-- The plugins the whole-body scripts build their graphs from.
function hrp2.load_plugins()
  for _, p in ipairs{"std", "simulation", "dynamics", "sot", "compliance", "vsa"} do load_plugin(p) end
end

-- Actuated joints in order (legs, chest, head, arms), as the URDF and robot.md list them.
local joints = {}
for _, side in ipairs({"r", "l"}) do
  for _, j in ipairs({"hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll"}) do
    joints[#joints + 1] = side .. "_" .. j
  end
end
for _, j in ipairs({"chest_yaw", "chest_pitch", "head_yaw", "head_pitch"}) do joints[#joints + 1] = j end
for _, side in ipairs({"r", "l"}) do
  for _, j in ipairs({"shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_yaw", "wrist_pitch", "hand"}) do
    joints[#joints + 1] = side .. "_" .. j
  end
end
hrp2.joints = joints
-- A joint's index (1-based) in hrp2.joints, or an error naming the joints.
function hrp2.joint_index(name)
  for j, n in ipairs(joints) do if n == name then return j end end
  error("no joint '" .. tostring(name) .. "'; the joints: " .. table.concat(joints, " "), 2)
end

-- The paper's assignment (§V-B): AwAS on the hips, MACCEPA on the knees; AwAS elsewhere.
-- hrp2.actuator(name) -> {model = "AwAS" | "MACCEPA", parameters = {name = value, ...}}: the
-- actuator of joint `name`, with the parameters hrp2.joint_stage sets on its plant
-- (VsaActuatorArray) and its MPC (VsaMpcBank) through model_parameter, so both agree, and
-- hrp2.stiffness_range and hrp2.stiffness_lead compute from. Sizing and rates: [proposal]
-- of docs/actuators.md ("Proposed limits and their scaling to HRP-2 joints"), one size for
-- every joint (its rule A, k proportional to the joint's torque, is not applied). Motor 1
-- at 13 rad/s and 4333 rad/s^2 at the link (issue 16, the lead's sizing [derived]: the
-- link's 6 rad/s plus 7 to step 10 N m in 15 ms, and the 3 ms stop from full rate of the
-- former 6 rad/s / 2000 rad/s^2; take-off overshoot 12 -> 0 %, docs/actuators.md); the
-- model classes keep 6 / 2000, the paper's single-actuator size (vsa_A*).
-- A script may change hrp2.actuator_sizes before it builds its stages (jump.lua x1_rate=,
-- x1_accel=, knee_down_rate=). The knees' pretension lowers at the model's 0.7 m/s. (It was held at
-- 0.1 while the jump's compliance stage asked the knees ~30 N m/rad, which they reached at
-- 0.7 and could not land with; its torque bound on the landing's predicted torque,
-- jump.lua landing_torque, now keeps K* at what they carry.)
local actuator_sizes = {
  AwAS = {k = 1e5, x1_min = -0.25, x1_max = 0.25, x2_min = 0.02, x2_max = 0.10,
          x1_rate_max = 13, x2_rate_max = 0.4, x2_rate_down_max = 0.4, x1_accel_max = 4333, x2_accel_max = 40},
  MACCEPA = {k = 2e4, B = 0.08, C = 0.25, x1_min = -0.6, x1_max = 0.6, x2_min = 0.0, x2_max = 0.20,
             x1_rate_max = 13, x2_rate_max = 0.1, x2_rate_down_max = 0.7, x1_accel_max = 4333, x2_accel_max = 20},
}
hrp2.actuator_sizes = actuator_sizes
-- The order model_parameter sets them in (the limits keep min < max at every step).
local parameter_order = {"k", "B", "C", "x1_min", "x1_max", "x2_min", "x2_max", "x1_rate_max", "x2_rate_max",
                         "x2_rate_down_max", "x1_accel_max", "x2_accel_max"}
function hrp2.actuator(name)
  local model = name:find("knee") and "MACCEPA" or "AwAS"
  local parameters = {}
  for k, v in pairs(actuator_sizes[model]) do parameters[k] = v end
  return {model = model, parameters = parameters}
end
-- The actuators' model names in hrp2.joints' order, space separated (the entities' `models`).
function hrp2.actuator_models()
  local names = {}
  for a, name in ipairs(joints) do names[a] = hrp2.actuator(name).model end
  return table.concat(names, " ")
end
-- Set every joint's actuator parameters on an entity with model_parameter(joint, name, value)
-- (VsaActuatorArray, VsaMpcBank).
function hrp2.set_actuator_parameters(entity)
  for a, name in ipairs(joints) do
    local p = hrp2.actuator(name).parameters
    for _, key in ipairs(parameter_order) do
      if p[key] ~= nil then entity:model_parameter(a - 1, key, p[key]) end
    end
  end
end

-- The stiffness at zero deflection as a function of x2, and its inverse, of an actuator
-- table (docs/actuators.md): AwAS K0 = 2 k r^2, MACCEPA K0 = k B C P / (C - B).
local function k0_of(act, x2)
  local p = act.parameters
  if act.model == "AwAS" then return 2 * p.k * x2 * x2 end
  return p.k * p.B * p.C * x2 / (p.C - p.B)
end
local function x2_of(act, K)
  local p = act.parameters
  if act.model == "AwAS" then return math.sqrt(math.max(K, 0) / (2 * p.k)) end
  return K * (p.C - p.B) / (p.k * p.B * p.C)
end
hrp2.stiffness_at_x2, hrp2.x2_at_stiffness = k0_of, x2_of
-- The MPC's barrier margin, a fraction of each range (VsaCostWeights::barrier_margin).
hrp2.barrier_margin = 0.05

-- Joint PD gains from the joint-space inertia M (nv x nv, Lua rows) at half-sitting:
-- stiffness by joint class; settling damping max(80, 0.1 M_jj / dt) on legs and chest
-- (stiff and well damped, for ideal torque sources), 0.7 of critical elsewhere; on VSAs
-- at most 0.5 of critical (more rings with the actuators' torque lag).
function hrp2.gains(M, dt)
  local kp, kd_settle, kd_vsa = {}, {}, {}
  for a, name in ipairs(joints) do
    local m_jj = M[6 + a][6 + a]
    local gain = 3000
    if name:find("head") then gain = 100 end
    if name:find("shoulder") or name:find("elbow") then gain = 300 end
    if name:find("wrist") or name:find("hand") then gain = 30 end
    kp[a] = gain
    kd_settle[a] = gain == 3000 and math.max(80, 0.1 * m_jj / dt) or 2 * 0.7 * math.sqrt(gain * m_jj)
    kd_vsa[a] = math.min(kd_settle[a], 2 * 0.5 * math.sqrt(gain * m_jj))
  end
  return kp, kd_settle, kd_vsa
end

function hrp2.diagonal(d)
  local m = {}
  for i = 1, #d do
    m[i] = {}
    for j = 1, #d do m[i][j] = (i == j) and d[i] or 0 end
  end
  return m
end

function hrp2.negated(v)
  local r = {}
  for i = 1, #v do r[i] = -v[i] end
  return r
end

-- A joint PD of std entities: pd.out = Kp (q_ref - q) - Kd q' from the robot's joint
-- state (a WholeBodySimulator); pd.kd is the Gain whose matrix is -Kd.
function hrp2.joint_pd(robot, q_ref, kp, kd)
  local ref = new("Constant", "q_ref", {value = q_ref})
  local err = new("Sum", "error", {sign = -1})
  local kp_gain = new("Gain", "kp", {matrix = hrp2.diagonal(kp)})
  local kd_gain = new("Gain", "kd", {matrix = hrp2.diagonal(hrp2.negated(kd))})
  local pd = new("Sum", "pd")
  plug(ref.out, err.a)
  plug(robot.joint_q, err.b)
  plug(err.out, kp_gain.u)
  plug(robot.joint_v, kd_gain.u)
  plug(kp_gain.out, pd.a)
  plug(kd_gain.out, pd.b)
  return {out = pd.out, kd = kd_gain}
end

-- The start of every whole-body scenario: the simulator (`robot`, in half-sitting), a
-- RobotDynamics `model` with the given frames, and 1 s on ideal torque sources under a
-- stiff, well-damped joint PD (kd_settle) that lands and settles the robot.
function hrp2.settle(frames)
  local robot = new("WholeBodySimulator", "robot")
  robot.urdf = hrp2.urdf
  local q_half = robot.q(now())
  local model = new("RobotDynamics", "model", {urdf = hrp2.urdf})
  for _, f in ipairs(frames) do model:add_frame(f) end
  set(model.q, q_half)
  local kp, kd_settle = hrp2.gains(model.M(now()), dt())
  local q_ref = {}
  for a = 1, #joints do q_ref[a] = q_half[7 + a] end
  local pd = hrp2.joint_pd(robot, q_ref, kp, kd_settle)
  plug(pd.out, robot.tau)
  sink(robot.q)
  run{seconds = 1.0}
  return robot, model, q_ref, pd
end

-- The whole-body torque stage's base: the model follows the simulator, and a
-- SotTorqueSolver (support-consistent metric) has both soles as rigid supports; tasks
-- are the caller's.
-- constrained: a table of the constrained mode's parameters (friction, sole_length, ...,
-- torque_limit; docs/hqp.md sec. 6) puts the stage on the hierarchical QP with a wrench
-- cone per sole (its placement plugged from the model); nil: the equality-only stage.
function hrp2.whole_body_stage(robot, model, constrained)
  plug(robot.q, model.q)
  plug(robot.v, model.v)
  local sot = new("SotTorqueSolver", "sot", {nv = model:nv(), metric = "support_consistent"})
  if constrained then
    sot.constrained = true
    for k, v in pairs(constrained) do sot[k] = v end
  end
  plug(model.M, sot.M)
  plug(model.b, sot.b)
  for _, f in ipairs{"r_sole", "l_sole"} do
    sot:add_contact(f, 6)
    plug(model[f .. "_J"], sot[f .. "_J"])
    plug(model[f .. "_dJv"], sot[f .. "_drift"])
    if constrained then plug(model[f .. "_placement"], sot[f .. "_placement"]) end
  end
  return sot
end

-- Joint-limit avoidance on the constrained stage: a JointLimitBounds entity's acceleration
-- bounds as SotTorqueSolver's first task below the supports, above every other task
-- (docs/hqp.md sec. 6.10). o: a_max (the braking each joint counts on, 40 rad/s^2), dt (how
-- long the stage holds an acceleration: its period, 1e-3 s), margin (inside the file's
-- limits, 0 rad), tight = {joint name, rad}: that joint's limits at rad either side of
-- where it is now (to see the bounds work where a push would cross them). Returns the entity.
function hrp2.joint_limit_task(robot, model, sot, o)
  local lo, hi = model:lower_position_limit(), model:upper_position_limit()
  local na, margin = #joints, o.margin or 0
  local first = #lo - na  -- the joints are the last na coordinates of q
  local q_min, q_max = {}, {}
  for j = 1, na do
    q_min[j] = lo[first + j] + margin
    q_max[j] = hi[first + j] - margin
  end
  if o.tight then
    local j = hrp2.joint_index(o.tight[1])
    local q = robot.q(now())[first + j]
    q_min[j], q_max[j] = q - o.tight[2], q + o.tight[2]
  end
  local jl = new("JointLimitBounds", "joint_limits", {q_min = q_min, q_max = q_max, a_max = {o.a_max or 40},
                                                      dt = o.dt or 1e-3})
  plug(robot.q, jl.q)
  plug(robot.v, jl.v)
  sot:add_inequality("joint_limits", na)
  for _, s in ipairs{"J", "drift", "lower", "upper"} do plug(jl[s], sot["joint_limits_" .. s]) end
  return jl
end

-- The CoM kept viable on the constrained stage: a ComViabilityBounds entity's bounds on the
-- CoM's x, y acceleration (held `horizon` s, the capture point stays `margin` inside the
-- soles' box: docs/hqp.md sec. 6.14) as SotTorqueSolver's task below the supports and the
-- joint limits, above the CoM task (call it before that task is added). o: horizon (1e-3 s),
-- margin (0.02 m). The box and the pendulum's height are the model's now (the soles side by
-- side on level ground: scripts/wholebody/capture_point.lua's support_box). Returns the entity.
function hrp2.com_viability_task(robot, model, sot, o)
  assert(sot.constrained, "com_viability is bounds: it needs the constrained stage")
  o = o or {}
  local box = dofile("scripts/wholebody/capture_point.lua").support_box(model)
  local ground = 0.5 * (model.r_sole_placement(now())[3][4] + model.l_sole_placement(now())[3][4])
  local vb = new("ComViabilityBounds", "com_viability", {com_height = model.com(now())[3] - ground,
                                                         horizon = o.horizon or 1e-3, margin = o.margin or 0.02,
                                                         support = box})
  plug(model.com, vb.com)
  plug(model.Jcom, vb.Jcom)
  plug(model.com_drift, vb.com_drift)
  plug(robot.v, vb.dq)
  sot:add_inequality("com_viability", 2)
  for _, s in ipairs{"J", "drift", "lower", "upper"} do plug(vb[s], sot["com_viability_" .. s]) end
  sink(vb.viable)
  return vb
end

-- Torque bounds from the actuators' rates on the constrained stage (docs/hqp.md sec. 6.12):
-- each joint's torque kept within what its VSA can reach, at its motor rate and acceleration
-- limits, by the time the stage's torque stops applying: its period plus its latency
-- (`horizon_ticks` base ticks; 20 at 1 kHz with the rate groups' 1 ms latency).
-- VsaActuatorArray.torque_lower/upper into SotTorqueSolver.torque_lower/upper, intersected
-- with its torque_limit. Plug before hrp2.rate_groups (the bounds cross into the stage's group).
-- yield: where the bounds and the cones cannot both hold, the cones win (the solve is made
-- again without the bounds: SotTorqueSolver.torque_bounds_yield).
function hrp2.rate_torque_limits(sot, vsa, horizon_ticks, yield)
  assert(sot.constrained, "rate_torque_limits are bounds: they need the constrained stage")
  vsa.reach_horizon = horizon_ticks * dt()
  sot.torque_bounds_yield = yield and true or false
  plug(vsa.torque_lower, sot.torque_lower)
  plug(vsa.torque_upper, sot.torque_upper)
end

-- Each joint's torque rate [N m/s] for the constrained stage's torque-rate level
-- (SotTorqueSolver.torque_rate, docs/hqp.md sec. 6.14): the step its actuator follows in
-- one period p from rest, K A1 (L^2 + (L + p)^2) / 2 over p with L = 2 p (sec. 6.12's step
-- bound; K at mid stiffness: AwAS 720, the MACCEPA knee 235 N m/rad; A1 its motor 1's
-- acceleration limit): 20.3 and 6.6 N m per 1 ms at 4333 rad/s^2 (9.4 and 3.1 at the former
-- 2000, the SotTorqueSolver default's 9400 N m/s). period: the stage's [s] (default 1e-3).
function hrp2.actuator_torque_rates(period)
  local p = period or 1e-3
  local L = 2 * p
  local K_mid = {AwAS = 720, MACCEPA = 235}
  local rates = {}
  for a, name in ipairs(joints) do
    local act = hrp2.actuator(name)
    rates[a] = K_mid[act.model] * act.parameters.x1_accel_max * (L * L + (L + p) * (L + p)) / 2 / p
  end
  return rates
end

-- A TaskFeature named `name` (kind "vector" or "orientation", PD gains kp, kd) reading
-- the robot's velocity; the caller plugs its J, drift and measurement.
function hrp2.feature(robot, name, kind, kp, kd)
  local t = new("TaskFeature", name, {kind = kind, kp = kp, kd = kd})
  plug(robot.v, t.dq)
  return t
end

-- The feature's task as the SOT's next level `name` of `rows` rows.
function hrp2.add_task(sot, t, name, rows)
  sot:add_task(name, rows)
  plug(t.task_J, sot[name .. "_J"])
  plug(t.task_drift, sot[name .. "_drift"])
  plug(t.ddx_ref, sot[name .. "_ddx_ref"])
end

-- The lowest level: every actuated joint toward q_ref (half-sitting), in what the higher
-- tasks leave free, lightly damped (0.01) where they leave little.
function hrp2.posture_task(robot, model, sot, q_ref)
  local n, nv = #joints, model:nv()
  local S = {}
  for i = 1, n do
    S[i] = {}
    for j = 1, nv do S[i][j] = (j == i + 6) and 1 or 0 end
  end
  local posture = hrp2.feature(robot, "posture", "vector", 100, 20)
  posture.J = S
  local zeros = {}
  for a = 1, n do zeros[a] = 0 end
  posture.drift = zeros  -- a constant Jacobian has no drift
  plug(robot.joint_q, posture.p)
  posture.p_ref = q_ref
  hrp2.add_task(sot, posture, "posture", n)
  if not sot.constrained then sot.posture_damping = 0.01 end  -- the constrained mode has no damping
  return posture
end

-- The joint stage between a torque reference (a signal of 30) and the robot: a
-- VsaActuatorArray on the robot's joints (its springs put at rest at the reference's
-- current torques, so the switch is an equilibrium), a VsaMpcBank (the 30 joints' MPCs,
-- solved four at a time in lockstep) tracking tau_ref through the stacked signals, and a
-- TorqueMetricsBank (every joint's tracking, stage.metrics[a] per joint). Replaces whatever
-- drove robot.tau. The metrics answer whole-run questions (hrp2.tracking over the run) for
-- any length and window questions (errors over a phase) over the last
-- options.metrics_window seconds (default: `seconds`, at most 10 s: 1.6 MB per joint); a
-- question outside them is an error that says so.
-- Stiffness references go to stage.bank.K_ref (30; NaN, the default: free stiffness).
--
--   tau_ref --> bank.tau_ref;  vsa.x, robot.joint_v, vsa.ddq --> bank.x, dq, ddq
--   bank.motor_accel --> vsa.motor_accel;  vsa.tau --> robot.tau
-- options (optional table): hold = "first_order" puts a FirstOrderHold between tau_ref
-- and the bank (period: options.period ticks, default 0: that of tau_ref, the whole-body stage's;
-- options.max_rate bounds its slope, default none): the MPCs then track the reference
-- extrapolated with the slope of its last two samples, that slope previewed
-- (bank.tau_ref_rate), instead of the held samples ("zero_order", the default). With
-- "zero_order", options.max_rate puts a RateLimiter there instead: the held samples, each
-- joint's rate bounded (N m/s).
-- options.metrics_window: seconds of samples the metrics keep (see above).
-- options.max_passes: VsaMpcBank.max_passes, a bounded fast tick (default: no cap).
function hrp2.joint_stage(robot, tau_ref, seconds, options)
  options = options or {}
  local hold = options.hold or "zero_order"
  if hold ~= "zero_order" and hold ~= "first_order" then
    error("hrp2.joint_stage: hold must be 'zero_order' or 'first_order', got '" .. tostring(hold) .. "'", 2)
  end
  local metrics_window = options.metrics_window or math.min(seconds, 10.0)
  if not (type(metrics_window) == "number" and metrics_window > 0 and metrics_window < math.huge) then
    error("hrp2.joint_stage: metrics_window must be a positive number of seconds, got " .. tostring(metrics_window), 2)
  end
  local n = #joints
  local models = {}
  for a, name in ipairs(joints) do models[a] = hrp2.actuator(name).model end
  local vsa = new("VsaActuatorArray", "vsa", {models = table.concat(models, " ")})
  plug(robot.joint_q, vsa.joint_q)
  plug(robot.joint_v, vsa.joint_v)
  hrp2.set_actuator_parameters(vsa)  -- before the rest: each parameter resets its joint
  vsa:rest_at_torque(tau_ref(now()))
  unplug(robot.tau)
  plug(vsa.tau, robot.tau)
  local bank = new("VsaMpcBank", "bank", {models = table.concat(models, " ")})
  hrp2.set_actuator_parameters(bank)  -- the MPCs predict the actuators the plant has
  -- max_passes: the cap on each lane group's DDP backward passes per tick, a bounded
  -- fast tick (VsaMpcBank.max_passes); nil or 0: no cap (the regression goldens' setting)
  if options.max_passes ~= nil then
    if math.type(options.max_passes) ~= "integer" or options.max_passes < 0 then
      error("hrp2.joint_stage: max_passes must be an integer >= 0 (0: no cap), got " .. tostring(options.max_passes), 2)
    end
    bank.max_passes = options.max_passes
  end
  local foh, limiter
  if hold == "first_order" then
    foh = new("FirstOrderHold", "tau_hold", {period = options.period or 0, max_rate = options.max_rate or math.huge})
    plug(tau_ref, foh.u)
    plug(foh.y, bank.tau_ref)
    plug(foh.rate, bank.tau_ref_rate)
  elseif options.max_rate ~= nil and options.max_rate < math.huge then
    -- the held samples with their rate bounded: a step (a contact switch) becomes a ramp
    limiter = new("RateLimiter", "tau_limit", {max_rate = options.max_rate})
    plug(tau_ref, limiter.u)
    plug(limiter.y, bank.tau_ref)
  else
    plug(tau_ref, bank.tau_ref)
  end
  plug(vsa.x, bank.x)
  plug(robot.joint_v, bank.dq)
  plug(vsa.ddq, bank.ddq)
  plug(bank.motor_accel, vsa.motor_accel)
  sink(bank.motor_accel)
  local stage = {vsa = vsa, bank = bank, models = models, metrics = {}, hold = foh, limiter = limiter}
  -- The joints' tracking in one TorqueMetricsBank on the stacked signals (stage.metrics_bank,
  -- its queries take the joint, 0-based); stage.metrics[a] asks it about joint a as a
  -- TorqueMetrics on that joint would be asked (stage.metrics[a]:errors(t0, t1), ...).
  local m = new("TorqueMetricsBank", "metrics")
  m.capacity = math.floor(metrics_window / dt()) + 10  -- before size: the ring is sized for both
  m.size = n
  plug(tau_ref, m.ref)
  plug(vsa.tau, m.out)
  plug(bank.iterations, m.iterations)
  plug(bank.solve_us, m.solve_us)  -- the whole bank's time: the MPCs are solved together
  plug(bank.faults, m.faults)
  stage.metrics_bank = m
  for a = 1, n do stage.metrics[a] = hrp2.joint_metrics(m, a - 1) end
  return stage
end

-- Joint i's (0-based) figures of a TorqueMetricsBank `m`, asked as of a TorqueMetrics:
-- view:errors(t0, t1), view:solver(), view:steps(threshold), view:recovery(t_event, band);
-- samples(), kept() and clear() are the bank's (every joint is sampled at the same ticks).
function hrp2.joint_metrics(m, i)
  local view = {bank = m, joint = i}
  for _, query in ipairs{"errors", "solver", "steps", "recovery"} do
    view[query] = function(_, ...) return m[query](i, ...) end
  end
  for _, query in ipairs{"samples", "kept", "clear"} do
    view[query] = function(_, ...) return m[query](...) end
  end
  return view
end

-- Torque tracking of the joint stage over [t0, t1] s: RMS over the joints of each
-- joint's RMS error, the worst joint (index) and its RMS, mean MPC iterations per tick,
-- MPC faults.
function hrp2.tracking(stage, t0, t1)
  local n = #joints
  local sum_sq, worst, worst_rms, faults, iterations = 0, 1, -1, 0, 0
  for a = 1, n do
    local e = stage.metrics[a]:errors(t0, t1)
    local s = stage.metrics[a]:solver()
    sum_sq = sum_sq + e[1] ^ 2
    if e[1] > worst_rms then worst, worst_rms = a, e[1] end
    faults = faults + s[5]
    iterations = iterations + s[1] / n
  end
  return math.sqrt(sum_sq / n), worst, worst_rms, iterations, faults
end


-- The balance controller of balance.lua (and soak.lua), built on a settled robot: the
-- whole-body stage at 1 kHz (CoM held where it settled, chest upright, half-sitting
-- posture, both soles rigid supports), the joint stage (hrp2.joint_stage) and, with
-- options.compliance, the inverse-compliance stage at 200 Hz (both soles as support, the
-- waist soft along z with 1 / options.k_z, stiff otherwise, each joint bounded by its
-- actuator's stiffness range at zero deflection, docs/actuators.md), its K* to the MPCs.
--   options: seconds (the joint stage's run), compliance (false), k_z (20000 N/m),
--   rate_groups (default: hrp2.rate_groups, a table: its options; false: every stage in
--   the 10 kHz tick), wholebody_period (10 ticks: 1 kHz; 50: the paper's 200 Hz),
--   rate_torque_limits (nil; ticks, with constrained: hrp2.rate_torque_limits over that
--   horizon; rate_yield: its yield), and
--   hold, metrics_window as hrp2.joint_stage's
-- Returns {robot, model, q_ref, sot, com, chest, stage, vsa, models, compliance, t_switch}.
function hrp2.balance_controller(options)
  local c = {}
  c.robot, c.model, c.q_ref, c.fallback = hrp2.settle{"r_sole", "l_sole", "chest", "waist"}
  -- options.settle_ticks: that many more ticks on the joint PD before the switch (the
  -- two-process run's reference: its robot side holds on the PD until the controller is up)
  if (options.settle_ticks or 0) > 0 then run{ticks = options.settle_ticks} end
  local robot, model = c.robot, c.model
  -- The whole-body stages: 1 the CoM held where it settled, 2 the chest upright as it
  -- settled, 3 half-sitting in what they leave free; with compliance, the waist soft
  -- along z (hrp2.whole_body_controller).
  local wb = hrp2.whole_body_controller(robot, model, c.q_ref, {compliance = options.compliance, k_z = options.k_z,
                                                                constrained = options.constrained,
                                                                joint_limits = options.joint_limits,
                                                                com_viability = options.com_viability})
  c.sot, c.com, c.chest, c.posture, c.compliance, c.support = wb.sot, wb.com, wb.chest, wb.posture, wb.compliance,
                                                               wb.support
  c.joint_limits = wb.joint_limits
  c.com_viability = wb.com_viability
  local wb_period = options.wholebody_period or 10
  period(c.sot, wb_period)  -- the whole-body stage at 1 kHz (by default), held in between

  -- The VSAs between the whole-body stage and the robot.
  c.t_switch = now()
  c.stage = hrp2.joint_stage(robot, c.sot.tau, options.seconds,
                             {hold = options.hold, metrics_window = options.metrics_window})
  c.vsa, c.models = c.stage.vsa, c.stage.models
  if c.compliance then
    period(c.compliance, 50)
    plug(c.compliance.K, c.stage.bank.K_ref)
  end
  -- rate_torque_limits = ticks: the stage's torques within the actuators' reach over that
  -- horizon (its period and latency: 2 wb_period with the rate groups)
  if options.rate_torque_limits then
    hrp2.rate_torque_limits(c.sot, c.vsa, options.rate_torque_limits, options.rate_yield)
  end
  -- the viability bounds run with the whole-body stage (in its group)
  if c.com_viability and not c.wholebody then
    c.wholebody = {c.model, c.sot, c.com, c.chest, c.posture, c.com_viability, c.joint_limits}
  end
  if options.rate_groups ~= false then
    local groups = {wholebody_period = wb_period}
    for k, v in pairs(type(options.rate_groups) == "table" and options.rate_groups or {}) do groups[k] = v end
    hrp2.rate_groups(c, groups)
  end
  return c
end

-- The whole-body stage's period in base ticks for a rate in Hz (1000: the default; 200:
-- the paper's), refused unless it is a whole number of ticks.
function hrp2.wholebody_period(hz)
  local ticks = 1 / (hz * dt())
  local p = math.floor(ticks + 0.5)
  if not (hz > 0) or p < 1 or math.abs(ticks - p) > 1e-9 * ticks then
    error(string.format("wholebody_hz=%s is not a whole number of %g s ticks (1000 and 200 are)", tostring(hz), dt()), 2)
  end
  return p
end

-- The stiffness range of each joint's actuator at zero deflection, computed from its model
-- (hrp2.actuator) over the x2 its MPC's barrier lets the spring hold: [x2_min + m, x2_max - m],
-- m = barrier_margin (x2_max - x2_min) (what the compliance stage can ask and get, issue 16
-- item 2; the mechanical range is 80-2000 and 0-471 N m/rad). k_min, k_max: Lua arrays in
-- hrp2.joints' order. margin: the fraction (default hrp2.barrier_margin; 0: the mechanical range).
function hrp2.stiffness_range(margin)
  margin = margin or hrp2.barrier_margin
  local k_min, k_max = {}, {}
  for a, name in ipairs(joints) do
    local act = hrp2.actuator(name)
    local p = act.parameters
    local m = margin * (p.x2_max - p.x2_min)
    k_min[a], k_max[a] = k0_of(act, p.x2_min + m), k0_of(act, p.x2_max - m)
  end
  return k_min, k_max
end

-- The shortest time the stiffness motor of joint `name` takes to move the spring's stiffness
-- at zero deflection from K_from to K_to [s], from rest to rest within its rate limit (x2_rate_max
-- raising x2, x2_rate_down_max lowering it) and its acceleration limit a: the travel d in x2
-- over the rate v plus v / a (accelerate, cruise, brake), or 2 sqrt(d / a) if it never
-- reaches v. Returns the time, and the travel d [m].
function hrp2.stiffness_lead(name, K_from, K_to)
  local act = hrp2.actuator(name)
  local p = act.parameters
  local x_from = math.min(math.max(x2_of(act, K_from), p.x2_min), p.x2_max)
  local x_to = math.min(math.max(x2_of(act, K_to), p.x2_min), p.x2_max)
  local d = math.abs(x_to - x_from)
  local v = x_to >= x_from and p.x2_rate_max or p.x2_rate_down_max
  local a = p.x2_accel_max
  if d >= v * v / a then return d / v + v / a, d end
  return 2 * math.sqrt(d / a), d
end

-- The landing's torques predicted from the standing ones (jump.lua landing_torque=1), a
-- model of the touchdown: the ground carries n m g (n the landing's load factor) while the
-- CoM stops over `drop` m; every joint carries n times its standing torque, and the knees,
-- whose lever grows as the leg folds, the same at the folded leg. A planar leg (thigh a,
-- shank b, hrp2.leg; knee flexion q, 0 straight) pushed along the hip-ankle line of length
-- h = sqrt(a^2 + b^2 + 2 a b cos q) carries at the knee F a b sin q / h: folded by `drop`
-- (h' = h - drop) the knee carries (sin q' / h') / (sin q / h) times more.
-- tau_stand, q_stand: the standing joint torques and angles (Lua arrays, hrp2.joints' order).
-- Returns {tau = the torques, n = n, knee_factor = that ratio, knee_q = q'}.
hrp2.leg = {thigh = 0.3, shank = 0.3}  -- scripts/models/hrp2_vsa.urdf: knee and ankle 0.3 m below
function hrp2.landing_torque(tau_stand, q_stand, n, drop)
  local a_, b_ = hrp2.leg.thigh, hrp2.leg.shank
  local function lever(q) return math.sin(q) / math.sqrt(a_ ^ 2 + b_ ^ 2 + 2 * a_ * b_ * math.cos(q)) end
  local tau, knee_factor, knee_q = {}, 1, nil
  for j, name in ipairs(joints) do
    local f = 1
    if name:find("knee") then
      local q = q_stand[j]
      local h = math.sqrt(a_ ^ 2 + b_ ^ 2 + 2 * a_ * b_ * math.cos(q)) - drop
      if not (h > math.abs(a_ - b_)) then error(string.format("a drop of %.3f m folds the %s beyond its range", drop, name), 2) end
      local q_folded = math.acos((h * h - a_ ^ 2 - b_ ^ 2) / (2 * a_ * b_))
      f = lever(q_folded) / lever(q)
      knee_factor, knee_q = f, q_folded
    end
    tau[j] = n * f * math.abs(tau_stand[j])
  end
  return {tau = tau, n = n, knee_factor = knee_factor, knee_q = knee_q}
end

-- The deflection limit of joint `name`'s spring: the free zone the MPC's barrier leaves it,
-- x1 in [x1_min + m, x1_max - m], m = barrier_margin (x1_max - x1_min) (0.225 rad on AwAS,
-- 0.54 on MACCEPA; what the compliance stage's deflection_max defaults to).
function hrp2.deflection_limit(name)
  local p = hrp2.actuator(name).parameters
  local m = hrp2.barrier_margin * (p.x1_max - p.x1_min)
  return math.min(p.x1_max - m, -(p.x1_min + m))
end

-- The torque of actuator `act`'s spring at deflection a, its stiffness coordinate at x2: the
-- model's torque map (docs/actuators.md: AwAS k r^2 sin 2 phi, MACCEPA
-- k B C sin a (1 + (P - (C - B)) / L(a))).
local function spring_torque(act, x2, a)
  local p = act.parameters
  if act.model == "AwAS" then return p.k * x2 * x2 * math.sin(2 * a) end
  local L = math.sqrt(p.B ^ 2 + p.C ^ 2 - 2 * p.B * p.C * math.cos(a))
  return p.k * p.B * p.C * math.sin(a) * (1 + (x2 - (p.C - p.B)) / L)
end

-- The deflection at which joint `name`'s spring, its stiffness coordinate where K at zero
-- deflection is K0, carries the torque |tau|: spring_torque inverted by bisection on
-- [0, x1_max] where it rises. inf if it cannot carry it within x1_max.
function hrp2.spring_deflection(name, K0, tau)
  local act = hrp2.actuator(name)
  local p = act.parameters
  local x2 = x2_of(act, K0)
  local function torque(a) return spring_torque(act, x2, a) end
  local target = math.abs(tau)
  if torque(p.x1_max) < target then return math.huge end
  local lo, hi = 0, p.x1_max
  for _ = 1, 60 do
    local mid = 0.5 * (lo + hi)
    if torque(mid) < target then lo = mid else hi = mid end
  end
  return 0.5 * (lo + hi)
end

-- The exact torque bound of joint `name` (docs/compliance.md sec. 12, the compliance stage's
-- with actuators): the least stiffness at zero deflection K0 whose spring carries |tau| at
-- exactly its deflection limit d (hrp2.deflection_limit). The torque at d is affine in K0 on
-- both models, c + s K0 (AwAS: 0 + sin(2 d) / 2 K0; MACCEPA: k B C sin d (1 - (C - B) / L(d))
-- + (C - B) sin d / L(d) K0): K0 = (|tau| - c) / s, 0 for |tau| <= c. The linear |tau| / d is
-- too soft on AwAS and, on MACCEPA, above K0 = c / (d - s). Returns K0, c, s.
function hrp2.torque_bound(name, tau)
  local act = hrp2.actuator(name)
  local d = hrp2.deflection_limit(name)
  -- affine in K0: its value at K0 = 0 and its slope from K0 = 1, on the torque map itself
  local c = spring_torque(act, x2_of(act, 0), d)
  local s = spring_torque(act, x2_of(act, 1), d) - c
  return math.max(math.abs(tau) - c, 0) / s, c, s
end

-- The whole-body stages of hrp2.balance_controller on their own, for a process that has
-- no simulator (scripts/wholebody/two_process.lua), and balance_controller's own: `robot`
-- is any table of signals q, v and joint_q (an LCM subscriber's, a simulator's), `model` a
-- RobotDynamics with the frames r_sole, l_sole, chest and waist. The tasks' references are
-- taken from the model now (the CoM and the chest where they are), the posture's is q_ref;
-- no period is set (the caller's rate).
-- options: compliance (false), k_z (20000 N/m), constrained (nil: see whole_body_stage),
-- joint_limits (nil; with constrained: the options of hrp2.joint_limit_task),
-- com_viability (nil; with constrained: the options of hrp2.com_viability_task).
-- Returns {sot, com, chest, posture, compliance, support}.
function hrp2.whole_body_controller(robot, model, q_ref, options)
  options = options or {}
  local c = {}
  c.sot = hrp2.whole_body_stage(robot, model, options.constrained)
  if options.joint_limits then
    assert(options.constrained, "joint limits are bounds: they need the constrained stage")
    c.joint_limits = hrp2.joint_limit_task(robot, model, c.sot, options.joint_limits)
  end
  if options.com_viability then  -- below the joint limits, above the CoM task
    c.com_viability = hrp2.com_viability_task(robot, model, c.sot, options.com_viability)
  end
  -- a 3-row task through a TaskFeature on the model: its Jacobian, drift and measure
  -- (into the feature's input `measured`), the reference where the model is now
  local function model_task(name, kind, J, drift, measure, measured)
    local t = hrp2.feature(robot, name, kind, 100, 20)
    plug(J, t.J)
    plug(drift, t.drift)
    plug(measure, t[measured])
    t[measured .. "_ref"] = measure(now())
    hrp2.add_task(c.sot, t, name, 3)
    return t
  end
  c.com = model_task("com", "vector", model.Jcom, model.com_drift, model.com, "p")
  c.chest = model_task("chest", "orientation", model.chest_J, model.chest_dJv, model.chest_placement, "placement")
  c.posture = hrp2.posture_task(robot, model, c.sot, q_ref)
  sink(c.sot.fault)
  if not options.compliance then return c end
  local k_min, k_max = hrp2.stiffness_range()
  local compliance = new("ComplianceSolver", "compliance", {na = #joints, ns = 12, bounded = true, K_min = k_min,
                                                            K_max = k_max})
  local support = new("RowStack", "support_J")
  plug(model.r_sole_J, support.a)
  plug(model.l_sole_J, support.b)
  plug(support.out, compliance.support_J)
  compliance:add_task("waist", 6)
  plug(model.waist_J, compliance.waist_J)
  compliance.waist_gamma_ref = hrp2.diagonal{0, 0, 1 / (options.k_z or 20000.0), 0, 0, 0}  -- soft in z only
  sink(compliance.fault)
  c.compliance, c.support = compliance, support
  return c
end

-- Re-aim the tasks of hrp2.whole_body_controller at where the model is now (the CoM and
-- the chest), e.g. once a remote robot's state has arrived.
function hrp2.hold_here(c, model)
  c.com.p_ref = model.com(now())
  c.chest.placement_ref = model.chest_placement(now())
end

-- The live layout (docs/realtime.md): the whole-body stage (model, tasks, SOT) in the
-- rate group "wholebody", every 10 ticks (1 kHz), its torques reaching the joint stage
-- 10 ticks (1 ms) after the state they come from; the compliance stage in "compliance",
-- every 50 ticks (200 Hz), its K* reaching the MPCs 5 ms later. The joint stage, the
-- simulator and the metrics stay in the 10 kHz base group. Paced, both groups run on
-- their own threads on CPU `cpu` (default 1), the base group on the run's thread.
-- c.wholebody lists the whole-body stage's entities (default: the balance's model, sot,
-- com, chest, posture, joint_limits); c.stage (the joint stage) may be nil (ideal actuators).
-- options.wholebody_period: its period and latency in base ticks (default 10: 1 kHz and
-- 1 ms; hrp2.wholebody_period(hz) gives it from a rate, 50 for the paper's 200 Hz).
-- Safe mode: after `max_overruns` (default 3) whole-body results late in a row (paced),
-- the torques the base group sees come from c.fallback (the settling joint PD,
-- hrp2.settle) until a result is on time again; without a fallback they are held.
-- Returns the boundaries made.
function hrp2.rate_groups(c, options)
  options = type(options) == "table" and options or {}
  local cpu = options.cpu or 1
  local p = options.wholebody_period or 10  -- 50: the paper's 200 Hz
  group("wholebody", {period = p, latency = p, cpu = cpu, priority = options.priority or 0,
                      max_overruns = options.max_overruns or 3})
  local made = assign(c.wholebody or {c.model, c.sot, c.com, c.chest, c.posture, c.joint_limits}, "wholebody",
                      {boundaries = true})
  if c.fallback then plug(c.fallback.out, E.sot_tau_to_base.fallback) end
  -- the torques now change at the multiples of p through their boundary (period 1): the
  -- first-order hold is told the period its source no longer carries
  if c.stage and c.stage.hold then c.stage.hold.period = p end
  if c.compliance then
    group("compliance", {period = 50, latency = 50, cpu = cpu, priority = math.max(0, (options.priority or 0) - 1)})
    for _, b in ipairs(assign({c.compliance, c.support}, "compliance", {boundaries = true})) do made[#made + 1] = b end
  end
  return made
end

return hrp2
