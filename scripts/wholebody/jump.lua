-- The paper's whole-body experiment (Geoffroy et al., ECC 2014, sec. V-B): the HRP-2-sized
-- humanoid jumps on site. Phases after de Lasa et al. 2010 (docs/robot.md):
--   settle   joint PD on torque sources (as balance.lua), then the whole-body stage standing
--   crouch   the CoM down by (stroke - rise), a HermiteSegment at rest at both ends
--   thrust   the CoM up by `stroke` in 2 stroke / v_to s, ending at the take-off speed
--            v_to = sqrt(2 g height) (constant 6.5 m/s^2 for 0.10 m and 0.15 m); the chest
--            orientation held (no rotation of the trunk: the angular momentum stays small)
--   flight   both supports released (SotTorqueSolver's <contact>_active) and the CoM task
--            dropped (no torque moves the CoM in flight); the feet kept flat (orientation
--            tasks), the legs brought to the landing posture (half-sitting) by the posture
--            task; ends at the first ground contact after 0.05 s (robot.contacts), at most 0.8 s
--   landing  supports back, the stage's torque blended in from the flight's (land_blend); the
--            CoM from its touchdown state (position, velocity) to standing at rest by a
--            HermiteSegment; with `compliance`, the inverse-compliance
--            stage makes the soles soft (the paper's gamma*_foot, docs/compliance.md sec. 7)
--            and its K* goes to the MPCs' K_ref
--   stand    the robot at rest (the end figures 0.6 s into it).
-- The phases are data: a table run by a Sequencer inside the tick (scripts/sequence.lua),
-- each switch at an exact tick, in one run{} as long as the longest jump (a 0.8 s flight);
-- the figures come from the traces after the run.
--
--   simulator q, v --> RobotDynamics --> TaskFeatures --> SotTorqueSolver (1 kHz) --> tau (30)
--   tau --> robot.tau directly (actuators=ideal), or --> VsaMpcBank (30 MPCs, 10 kHz) --> VsaActuatorArray
--   --> robot.tau (actuators=vsa: MACCEPA knees, AwAS elsewhere, hrp2.lua)
--
--   sotvsa scripts/wholebody/jump.lua [out_dir] [key=value ...] [compliance]
--     actuators=ideal|vsa (ideal)   height=0.10 (jump height target, m: v_to = sqrt(2 g h))
--     stroke=0.15 (thrust stroke, m)  rise=-0.03 (take-off CoM above standing, m: below it, with the
--     knees still bent, the legs extend slower for the same CoM speed: knee 9.8 rad/s at
--     take-off instead of 15.2 for rise=0.02, against the motors' x1_rate)
--     compliance (landing compliance; with vsa its K* drives the MPCs' K_ref)
--     reach=0|1 (with compliance: K held inside the MPCs' barrier, and stiff enough that each spring
--     carries |tau*| within its deflection limit, the models' exact bound, hrp2.torque_bound;
--     1 with groups=1, else 0)
--     landing_torque=0|1 (with reach=1: the torque bound on the landing's predicted torque instead of
--     the stage's current one, which is ~0 in the flight: n |tau_stand|, n = 1 + a_land / g from the
--     landing segment's first deceleration at the ballistic touchdown speed, the knees' at the leg
--     folded by the CoM's stopping distance, hrp2.landing_torque; default: reach's)
--     weak_joints=1e-8 (with compliance: a joint whose reach on a sole's task is below this fraction of
--     the strongest joint's takes no part in it, the stage's weak_joint_threshold; 0: every joint, and
--     the roll joints' K*, seen through levers of microns, flipped between their bounds)
--     x1_rate=13 (rad/s: every VSA's motor-1 rate limit, plant and MPCs; default: hrp2.actuator_sizes', 13;
--     6, the size before issue 16: take-off overshoot 0 -> 12 %, docs/actuators.md)
--     x1_accel=4333 (rad/s^2: every VSA's motor-1 acceleration limit, plant and MPCs; default:
--     hrp2.actuator_sizes', 4333, the 3 ms stop from full rate of the former 6 / 2000; x1_rate=13
--     x1_accel=2000 lands the knees 15 % above their impact reference, docs/actuators.md)
--     knee_down_rate=0.7 (m/s: the MACCEPA knees' pretension lowering K, plant and MPCs; the model's, hrp2.lua)
--     lead_in_thrust=0|1 (0: the landing's K* commanded at the release; 1: a stiffness lead longer than the
--     flight commands it before, in the thrust)
--     flight_chest=0|1 (chest orientation task in flight, 0)  flight_feet=0|1 (feet flat, 1)
--     land=0.6 (duration of the landing's CoM segment, s)
--     onset=0 (s: > 0 ramps the thrust's acceleration up from 0 over that time first)
--     hold=zero_order|first_order (with vsa: how the MPCs see the 1 kHz torques, held or
--     extrapolated with their last slope; hrp2.joint_stage)  hold_max_rate=inf (N m/s: bound
--     on that slope; with zero_order, a RateLimiter on the held torques)
--     groups=1 (the live layout, hrp2.rate_groups: the whole-body stage in its 1 kHz rate
--     group with 1 ms latency, the compliance stage at 200 Hz with 5 ms; 0: every stage in
--     the 10 kHz tick, no latency)  wholebody_hz=1000 (the whole-body stage's rate; 200: the
--     paper's, with 5 ms latency on the rate groups)
--     threads=1 (live: the rate groups on their threads; 0: inline on the run's thread, never
--     late, so always reproducible, at the cost of the base group's deadlines)
--     max_passes=0 (with vsa: the MPC bank's DDP passes per tick, a bounded fast tick for a
--     live run; 0: no cap, the goldens' setting; hrp2.joint_stage)
--     jumps=1 (jumps=N: N jumps, each after 1 s of standing; the figures are the first's,
--     the torque tracking the last 10 s', the MPC iterations the whole run's)
--     helpers=0 (helpers=1: the MPC bank's lane groups shared with a helper thread, on
--     CPU 1 when live; the same values, a shorter tick)
--     live=1 (paced in real time at 10 kHz: SCHED_FIFO 80 on CPU 0, the groups' threads 70
--     on CPU 1, memory locked, as root; the first 0.25 s, standing, warm up; prints what
--     the paced run measured; the same traces as a fast run when it had no overrun)
--     constrained=1|0 (1: the whole-body stage on the hierarchical QP, a wrench cone per sole,
--     friction 0.5 inside the simulator's 0.8, docs/hqp.md sec. 6; 0: the equality-only stage)
--     takeoff=ramp|switch (ramp: the thrust ends with an `unload` phase in which the CoM's
--     acceleration goes linearly from the thrust's to -g and, on the constrained stage, each
--     sole's normal-force bound from unload_margin times its share of the planned force to 0,
--     so the soles carry nothing at the release; there the stage's torque blends from the
--     unloaded stance's into the flight tasks' over `blend` s (SotTorqueSolver:blend): no
--     torque step (docs/hqp.md sec. 6.11). switch: the soles released at the thrust's end in
--     one tick, the old take-off)  unload=0.03 (s)  blend=0.06 (s)  unload_margin=1.2
--     rate_torque_limits=0|1 (with vsa and constrained=1: each joint's torque within what its
--     VSA reaches over the stage's period and latency at its motor limits, hrp2.rate_torque_limits,
--     docs/hqp.md sec. 6.12; its figures: the reference's largest 1 ms steps at take-off and landing)
--     rate_horizon=0 (s: the reach's horizon; 0: the stage's period + latency)
--     rate_yield=0|1 (1: where the bounds and the cones cannot both hold, the cones win)
--     torque_rate=0 (N m/s: the constrained stage's torque-rate level, docs/hqp.md sec. 6.14; 0: off,
--     the jump's default: its release is already continuous (unload + blend), and there the level's
--     second solve takes ~2.6 ms, beyond the 1 kHz stage's tick; 9400: the entity's default)
--     land_blend=-1 (s: at the landing the stage's torque blends from the flight's into the stance
--     solves' over that time, SotTorqueSolver:blend; -1: two of the stage's periods, at least 5 ms;
--     0: the stance torque at once. The first stance solve sees the impact itself, the soles
--     still turning flat, and its torque is off: hip pitch 9.7 N m for 1 ms, then -1.9;
--     the blend starts from the flight's torque and gives that solve no weight,
--     docs/compliance.md sec. 14)
-- writes <out_dir>/jump.csv (1 kHz), jump_force.csv (10 kHz: ground force, contacts) and
-- jump.png; prints the metrics; exits non-zero if there was no flight (every corner off
-- the ground for > 0.1 s), if the robot does not end standing, or on an MPC fault.
local out = arg and arg[1] or "out"
local opt = {actuators = "ideal", height = 0.10, stroke = 0.15, rise = -0.03, compliance = false, land = 0.6, onset = 0,
             flight_chest = 0, flight_feet = 1, hold = "zero_order", hold_max_rate = math.huge, groups = 1, live = 0, jumps = 1, max_passes = 0, threads = 1,
             wholebody_hz = 1000, helpers = 0, reach = -1, constrained = 1, takeoff = "ramp", unload = 0.03, blend = 0.06, unload_margin = 1.2,
             x1_rate = false, x1_accel = false, knee_down_rate = 0.7, lead_in_thrust = 0, landing_torque = -1, weak_joints = 1e-8,
             rate_torque_limits = 0, rate_horizon = 0, rate_yield = 0, land_blend = -1, torque_rate = 0}
for i = 2, (arg and #arg or 0) do
  local k, v = arg[i]:match("^([%w_]+)=(.+)$")
  if k then
    assert(opt[k] ~= nil, "unknown option " .. k)
    opt[k] = (v == "inf" and math.huge) or tonumber(v) or v
  elseif arg[i] == "compliance" then
    opt.compliance = true
  else
    error("unknown argument " .. arg[i] .. " (give key=value or compliance)")
  end
end
-- reach and landing_torque default to 1 on the rate groups (sot.tau reaches the compliance
-- stage through them), 0 without
if opt.reach == -1 then opt.reach = opt.groups == 1 and 1 or 0 end
if opt.landing_torque == -1 then opt.landing_torque = opt.reach end
if opt.takeoff ~= "ramp" and opt.takeoff ~= "switch" then
  error("takeoff must be ramp or switch, got " .. tostring(opt.takeoff))
end
if opt.constrained ~= 0 and opt.constrained ~= 1 then error("constrained must be 0 or 1, got " .. tostring(opt.constrained)) end
for _, k in ipairs{"unload", "unload_margin"} do
  if not (type(opt[k]) == "number" and opt[k] > 0) then error(k .. " must be > 0, got " .. tostring(opt[k])) end
end
if not (type(opt.blend) == "number" and opt.blend >= 0) then error("blend must be >= 0 s, got " .. tostring(opt.blend)) end
if not (type(opt.land_blend) == "number" and (opt.land_blend >= 0 or opt.land_blend == -1)) then
  error("land_blend must be >= 0 s (or -1: two of the whole-body stage's periods, at least 5 ms), got " .. tostring(opt.land_blend))
end
if opt.hold ~= "zero_order" and opt.hold ~= "first_order" then
  error("hold must be zero_order or first_order, got " .. tostring(opt.hold))
end
local with_vsa = opt.actuators == "vsa"
local os_util = dofile("scripts/os_util.lua")
local figures = dofile("scripts/metrics.lua")
os_util.mkdir(out)
dt(1e-4)
local g0 = 9.81


local hrp2 = dofile("scripts/wholebody/hrp2.lua")
hrp2.load_plugins()
-- x1_rate, x1_accel: false (not given) keeps hrp2's size; a number overrides it on every VSA
if opt.x1_rate ~= false then
  if not (type(opt.x1_rate) == "number" and opt.x1_rate > 0) then error("x1_rate must be > 0 rad/s, got " .. tostring(opt.x1_rate)) end
  for _, size in pairs(hrp2.actuator_sizes) do size.x1_rate_max = opt.x1_rate end
end
if opt.x1_accel ~= false then
  if not (type(opt.x1_accel) == "number" and opt.x1_accel > 0) then
    error("x1_accel must be > 0 rad/s^2, got " .. tostring(opt.x1_accel))
  end
  for _, size in pairs(hrp2.actuator_sizes) do size.x1_accel_max = opt.x1_accel end
end
if not (type(opt.knee_down_rate) == "number" and opt.knee_down_rate > 0) then
  error("knee_down_rate must be > 0 m/s, got " .. tostring(opt.knee_down_rate))
end
hrp2.actuator_sizes.MACCEPA.x2_rate_down_max = opt.knee_down_rate
local joints, n = hrp2.joints, #hrp2.joints
local function index_of(name)
  for a, j in ipairs(joints) do if j == name then return a end end
end

-- Settle: a joint PD on torque sources lands and settles the robot (hrp2.settle).
local robot, model, q_ref, settle_pd = hrp2.settle{"r_sole", "l_sole", "chest", "waist"}

-- The whole-body stage: contacts r_sole, l_sole; tasks com > momentum > chest > r_foot > l_foot > posture.
local mass = model:mass()
-- constrained=1: the hierarchical QP with the soles' wrench cones (friction 0.5: the pyramid
-- inside the simulator's mu = 0.8 at every corner; HRP-2's sole rectangle).
local constrained = opt.constrained == 1 and {friction = 0.5} or nil
if type(opt.torque_rate) ~= "number" or opt.torque_rate < 0 then
  error("torque_rate must be a number >= 0 (N m/s; 0: off), got " .. tostring(opt.torque_rate))
end
if constrained then constrained.torque_rate = opt.torque_rate > 0 and {opt.torque_rate} or {} end
local sot = hrp2.whole_body_stage(robot, model, constrained)
local function feature(name, kind, k, d) return hrp2.feature(robot, name, kind, k, d) end
local function add_task(t, name, rows) hrp2.add_task(sot, t, name, rows) end
-- 1: the CoM along a HermiteSegment (p, v, a into p_ref, v_ref, a_ref).
local com = feature("com", "vector", 100, 20)
plug(model.Jcom, com.J)
plug(model.com_drift, com.drift)
plug(model.com, com.p)
local com_path = new("HermiteSegment", "com_path")
local com_stand = model.com(now())
com_path:segment(com_stand, {0, 0, 0}, com_stand, {0, 0, 0}, 0, 1)  -- held (v sized: later segments copy in place)
plug(com_path.p, com.p_ref)
plug(com_path.v, com.v_ref)
plug(com_path.a, com.a_ref)
add_task(com, "com", 3)
-- takeoff=ramp on the constrained stage: the soles' normal-force bound in the unload (a
-- HermiteSegment of one value, plugged into <sole>_max_normal_force then; set below)
local takeoff_bound
if opt.takeoff == "ramp" and constrained then
  takeoff_bound = new("HermiteSegment", "takeoff_bound")
  takeoff_bound:segment({0}, {0}, {0}, {0}, 0, 1)  -- sized; the unload sets its segment
end
-- 2: the centroidal momentum: its angular part held at zero (de Lasa et al.), a damping
-- ddx_ref = -kd h of h = Ag v; its linear rows (m Jcom) are already fixed by the CoM task,
-- so their projection is rounding noise below the rank threshold and they add nothing.
local momentum = feature("momentum", "vector", 0, 20)
plug(model.Ag, momentum.J)
plug(model.dAg_v, momentum.drift)
momentum.p = {0, 0, 0, 0, 0, 0}
momentum.p_ref = {0, 0, 0, 0, 0, 0}
add_task(momentum, "momentum", 6)
-- 3: the chest upright as it settled.
local chest = feature("chest", "orientation", 100, 20)
plug(model.chest_J, chest.J)
plug(model.chest_dJv, chest.drift)
plug(model.chest_placement, chest.placement)
chest.placement_ref = model.chest_placement(now())
add_task(chest, "chest", 3)
-- 4, 5: the feet flat as they stand (flight only: on the ground the supports hold them).
local flat, foot_tasks = {}, {}
for _, f in ipairs{"r_sole", "l_sole"} do
  local name = f:sub(1, 1) .. "_foot"
  local t = feature(name, "orientation", 400, 40)
  plug(model[f .. "_J"], t.J)
  plug(model[f .. "_dJv"], t.drift)
  plug(model[f .. "_placement"], t.placement)
  t.placement_ref = model[f .. "_placement"](now())
  add_task(t, name, 3)
  sot[name .. "_active"] = false
  flat[#flat + 1] = name
  foot_tasks[#foot_tasks + 1] = t
end
-- 6: half-sitting, in what the higher tasks leave free.
local posture = hrp2.posture_task(robot, model, sot, q_ref)
local wb_period = hrp2.wholebody_period(opt.wholebody_hz)
period(sot, wb_period)  -- the whole-body stage at 1 kHz (by default), held in between
if opt.land_blend == -1 then opt.land_blend = math.max(0.005, 2 * wb_period * dt()) end
sink(sot.fault)

-- The actuators: the torques straight into the robot, or 30 VSAs through their MPCs.
local models, metrics, vsa, joint_stage = {}, {}, nil, nil
local t_switch = now()
local tau_actual
if with_vsa then
  -- its metrics keep 6 s (the whole run of one jump; of more, the last 10 s)
  local stage = hrp2.joint_stage(robot, sot.tau, opt.jumps > 1 and 10.0 or 6.0, {hold = opt.hold, max_rate = opt.hold_max_rate,
                                                                                   max_passes = math.tointeger(opt.max_passes)})
  models, metrics, vsa = stage.models, stage.metrics, stage.vsa
  joint_stage = stage
  tau_actual = vsa.tau
else
  unplug(robot.tau)
  plug(sot.tau, robot.tau)
  tau_actual = robot.tau
end

if opt.rate_torque_limits == 1 then
  assert(with_vsa and constrained, "rate_torque_limits=1 needs actuators=vsa and constrained=1")
  assert(type(opt.rate_horizon) == "number" and opt.rate_horizon >= 0, "rate_horizon must be >= 0 s")
  local horizon = opt.rate_horizon > 0 and math.floor(opt.rate_horizon / dt() + 0.5)
                  or (opt.groups == 1 and 2 * wb_period or wb_period)
  hrp2.rate_torque_limits(sot, vsa, horizon, opt.rate_yield == 1)
elseif opt.rate_torque_limits ~= 0 then
  error("rate_torque_limits must be 0 or 1, got " .. tostring(opt.rate_torque_limits))
end

-- The inverse-compliance stage (landing): soft soles, K* to the MPCs.
local compliance
-- The landing's load factor (landing_torque=1): the ground carries m (g + a) at the
-- touchdown, a the landing segment's first deceleration. That segment (a cubic, below) goes
-- from the touchdown at the ballistic speed v_to, the CoM `-rise` below standing, to
-- standing at rest in `land` s: a(0) = 6 d / T^2 + 4 v_to / T with d = -rise, T = land.
-- The CoM stops from v_to over v_to^2 / (2 a) at that deceleration: the landing's drop.
-- Returns n = 1 + a / g and that drop [m].
local function landing_load_factor(v_to)
  local a = 6 * -opt.rise / opt.land ^ 2 + 4 * v_to / opt.land
  return 1 + a / g0, v_to ^ 2 / (2 * a)
end
local landing_torque  -- {tau, n}: the predicted landing torques and load factor
if opt.compliance then
  local k_min, k_max = hrp2.stiffness_range()
  compliance = new("ComplianceSolver", "compliance", {na = n, ns = 6, bounded = true, K_min = k_min, K_max = k_max,
                                                     length_scale = 0.2, weak_joint_threshold = opt.weak_joints})
  -- gamma*_foot at the sole centre (docs/compliance.md sec. 7; world axes = the foot's up to
  -- the yaw, the soles are level): 1/2000 m/N along z, 1/40000 rad/(N m) in the two lateral
  -- rotations, stiff (0) otherwise. Each sole's compliance is taken relative to the waist
  -- (the support of this stage): the leg's own compliance, what meets the ground at touchdown.
  -- The full reference cannot be met within the actuators' ranges (the rotations would need
  -- joints stiffer than K_max) and, as one task, its stiff entries dominate and every joint
  -- goes to K_max; so the soft direction comes first (a task weighted on the z entry only),
  -- the whole reference second, in what is left.
  local gamma, W = {}, {}
  for i = 1, 6 do
    gamma[i], W[i] = {}, {}
    for j = 1, 6 do gamma[i][j], W[i][j] = 0, 0 end
  end
  gamma[3][3], gamma[4][4], gamma[5][5] = 1 / 2000, 1 / 40000, 1 / 40000
  W[3][3] = 1
  plug(model.waist_J, compliance.support_J)
  for _, level in ipairs{"_soft", ""} do
    for _, f in ipairs{"r_sole", "l_sole"} do
      compliance:add_task(f .. level, 6)
      plug(model[f .. "_J"], compliance[f .. level .. "_J"])
      compliance[f .. level .. "_gamma_ref"] = gamma
      if level == "_soft" then compliance:set_task_weights(f .. level, W) end
    end
  end
  if opt.reach == 1 then
    -- reachable references (issue 16 item 2): K where each MPC's barrier lets its spring
    -- hold it, and K at least the exact torque bound so the springs carry the torques
    -- within their deflection limits (docs/compliance.md sec. 12)
    assert(opt.groups == 1, "reach=1 needs groups=1 (sot.tau feeds the compliance stage)")
    compliance.actuators = hrp2.actuator_models()
    if opt.landing_torque == 1 then
      local n_land, drop = landing_load_factor(math.sqrt(2 * g0 * opt.height))
      landing_torque = hrp2.landing_torque(sot.tau(now()), robot.joint_q(now()), n_land, drop)
      landing_torque.drop = drop
      compliance.tau_ref = landing_torque.tau
    else
      plug(sot.tau, compliance.tau_ref)
    end
  elseif opt.landing_torque == 1 then
    error("landing_torque=1 needs reach=1 (the torque bound it feeds)")
  end
  if opt.landing_torque ~= 0 and opt.landing_torque ~= 1 then
    error("landing_torque must be 0 or 1, got " .. tostring(opt.landing_torque))
  end
  period(compliance, 50)
  sink(compliance.fault)
end

-- The live layout: the whole-body stage in its rate group (every 10 ticks, its torques
-- seen 1 ms later), the compliance stage in its own (every 50, 5 ms). The Sequencer stays
-- in the base group: its actions on the whole-body stage apply at that group's next tick.
local compliance_K = compliance and compliance.K  -- K* as the joint stage sees it
if opt.groups == 1 then
  local wholebody = {model, sot, com, com_path, momentum, chest, posture, takeoff_bound}
  for _, t in ipairs(foot_tasks) do wholebody[#wholebody + 1] = t end
  local groups = {wholebody_period = wb_period}
  if opt.live == 1 then groups.cpu, groups.priority = 1, 70 end
  hrp2.rate_groups({wholebody = wholebody, stage = joint_stage, compliance = compliance, fallback = settle_pd}, groups)
  if compliance and with_vsa then compliance_K = boundary(compliance.K, "base").out end
elseif opt.groups ~= 0 then
  error("groups must be 0 or 1, got " .. tostring(opt.groups))
end

-- Traces: 1 kHz for the plot, 10 kHz for the ground force and what the figures read at
-- exact ticks (the CoM, the thrust's link rates, the knee's spring stiffness).
local csv, force_csv, png = out .. "/jump.csv", out .. "/jump_force.csv", out .. "/jump.png"
local traced = {name = "trace_jump", file = csv, decimation = 10, robot.com, robot.com_velocity, com_path.p,
                sot.tau, tau_actual, robot.foot_wrenches, robot.contacts, robot.joint_q, robot.momentum,
                model.chest_placement, model.r_sole_placement, model.l_sole_placement, sot.fault, com_path.a}
if takeoff_bound then traced[#traced + 1] = takeoff_bound.p end
if vsa then traced[#traced + 1] = vsa.stiffness end
if opt.rate_torque_limits == 1 then  -- the bounds as the actuators give them, and the stage's status
  for _, sgn in ipairs{vsa.torque_lower, vsa.torque_upper, sot.status} do traced[#traced + 1] = sgn end
end
if compliance then
  traced[#traced + 1] = compliance.K
  traced[#traced + 1] = compliance.r_sole_gamma
end
local tracer = trace(traced)
local rate_joints = {"r_hip_pitch", "r_knee", "r_ankle_pitch"}  -- consecutive in hrp2.joints
local rates = new("Selection", "thrust_rates", {start = index_of(rate_joints[1]) - 1, length = #rate_joints})
plug(robot.joint_v, rates.u)
local force_traced = {name = "trace_force", file = force_csv, decimation = 1, robot.foot_wrenches, robot.contacts,
                      robot.point_forces,
                      robot.com, robot.com_velocity, rates.out}
if vsa then
  local knee_k = new("Selection", "knee_stiffness", {start = index_of("r_knee") - 1, length = 1})
  plug(vsa.stiffness, knee_k.u)
  force_traced[#force_traced + 1] = knee_k.out
end
local force_tracer = trace(force_traced)

-- The phases, as data: a Sequencer switches them inside the tick (scripts/sequence.lua:
-- exits tested on tick t's signals, the next phase's actions seen from tick t + 1).
local sequence = dofile("scripts/sequence.lua")
local v_to = math.sqrt(2 * g0 * opt.height)
local zero = {0, 0, 0}
-- The standing CoM, held from the crouch's start on (the landing's target).
local stand_com = new("Gain", "stand_com")
stand_com.u = com_stand
local T_thrust = 2 * opt.stroke / v_to  -- the whole thrust, its onset included
local phases = {
  -- Stand on the whole-body stage.
  {"stand", after = 0.3},
  -- Crouch: the CoM down by stroke - rise from where it stood.
  {"crouch", after = 1.0,
   entry = {{set_from = {stand_com, "u", robot.com}},
            {call = {com_path, "segment_from", sequence.read(robot.com), zero, {0, 0, opt.rise - opt.stroke}, zero,
                     sequence.time(0), sequence.time(0.8)}}}},
}
-- Thrust: from rest to (z_stand + rise, v_to) at constant acceleration v_to^2 / (2 stroke).
local thrust_dz, v_on = opt.stroke, 0
if opt.onset > 0 then
  -- the acceleration ramped from 0 to a = v_to^2 / (2 stroke) over `onset` s (a cubic from
  -- rest with d = v T / 3 and v = a T / 2 starts at zero acceleration and ends at a), so the
  -- springs are not asked for a torque step; then the constant-acceleration thrust
  local a = v_to ^ 2 / (2 * opt.stroke)
  v_on = a * opt.onset / 2
  local dz_on = v_on * opt.onset / 3
  phases[#phases + 1] = {"onset", after = opt.onset,
                         entry = {{call = {com_path, "chain", {0, 0, dz_on}, {0, 0, v_on}, sequence.time(0),
                                           sequence.time(opt.onset)}}}}
  thrust_dz = opt.stroke - dz_on
end
local T_main = 2 * thrust_dz / (v_on + v_to)
local thrust_a, unload_f0 = v_to ^ 2 / (2 * opt.stroke), nil  -- the thrust's acceleration; the bound's start
if opt.takeoff == "switch" then
  T_thrust = T_main + opt.onset
  phases[#phases + 1] = {"thrust", after = T_main,
                         entry = {{call = {com_path, "chain", {0, 0, thrust_dz}, {0, 0, v_to}, sequence.time(0),
                                           sequence.time(T_main)}}}}
else
  -- The thrust at constant acceleration a, then the unload: over T_u the acceleration goes
  -- linearly from a to -g (a cubic: the next HermiteSegment chained), so the ground force
  -- m (c'' + g) goes linearly to zero, and the CoM leaves at v_to at the same height (the
  -- same stroke) as the switch's. a is what makes the stroke (onset included) add up:
  --   v_1 = v_to + T_u (g - a) / 2,  dz_u = v_1 T_u + T_u^2 (2 a - g) / 6  (the unload)
  --   dz_main = (v_1^2 - v_on^2) / (2 a)                                     (the thrust)
  local T_u = opt.unload
  local function parts(a)
    local von = a * opt.onset / 2
    local v1 = v_to + T_u * (g0 - a) / 2
    local dz_u = v1 * T_u + T_u ^ 2 * (2 * a - g0) / 6
    local dz_main = (v1 ^ 2 - von ^ 2) / (2 * a)
    return von, von * opt.onset / 3, v1, dz_main, dz_u
  end
  local lo, hi = 0.1, 100
  for _ = 1, 200 do  -- the stroke falls as a grows
    local a = 0.5 * (lo + hi)
    local _, dz_on, _, dz_main, dz_u = parts(a)
    if dz_on + dz_main + dz_u > opt.stroke then lo = a else hi = a end
  end
  local a = 0.5 * (lo + hi)
  thrust_a = a
  local von, dz_on, v1, dz_main, dz_u = parts(a)
  assert(v1 > von and dz_main > 0, "unload=" .. opt.unload .. " is too long for this stroke and height")
  if opt.onset > 0 then  -- the onset's cubic for this a (replaces the one above)
    phases[#phases].entry = {{call = {com_path, "chain", {0, 0, dz_on}, {0, 0, von}, sequence.time(0),
                                      sequence.time(opt.onset)}}}
  end
  T_main = (v1 - von) / a
  T_thrust = opt.onset + T_main + T_u
  phases[#phases + 1] = {"thrust", after = T_main,
                         entry = {{call = {com_path, "chain", {0, 0, dz_main}, {0, 0, v1}, sequence.time(0),
                                           sequence.time(T_main)}}}}
  local unload = {{call = {com_path, "chain", {0, 0, dz_u}, {0, 0, v_to}, sequence.time(0), sequence.time(T_u)}}}
  if constrained then
    -- each sole's f_z <= a line from unload_margin times its share of the planned force at
    -- the unload's start to 0 at its end: above the plan until the end, where it makes the
    -- soles carry nothing whatever the CoM's feedback asks (a bound that binds while the CoM
    -- task still asks for more, unload_margin=1, makes the active set jump: docs/hqp.md 6.11)
    local f0 = opt.unload_margin * mass * (a + g0) / 2
    unload_f0 = f0
    unload[#unload + 1] = {call = {takeoff_bound, "segment", {f0}, {-f0 / T_u}, {0}, {-f0 / T_u}, sequence.time(0),
                                   sequence.time(T_u)}}
    for _, f in ipairs{"r_sole", "l_sole"} do
      unload[#unload + 1] = {plug = {takeoff_bound.p, sot[f .. "_max_normal_force"]}}
    end
  end
  phases[#phases + 1] = {"unload", after = T_u, entry = unload}
end
-- Flight: no supports, no CoM task; feet flat, legs to the landing posture; it ends at
-- the first ground contact after 0.05 s (the feet leave the ground after the thrust), or
-- after 0.8 s.
local flight = {{sot, "r_sole_active", false}, {sot, "l_sole_active", false}, {sot, "com_active", false},
                {sot, "momentum_active", false}, {sot, "chest_active", opt.flight_chest == 1},
                {posture, "kp", 400}, {posture, "kd", 40}}
for _, f in ipairs(flat) do flight[#flight + 1] = {sot, f .. "_active", opt.flight_feet == 1} end
if opt.takeoff == "ramp" then
  -- the flight's tasks take over from the unloaded stance's torque over `blend` s
  flight[#flight + 1] = {call = {sot, "blend", opt.blend}}
end
-- The landing's K* to the MPCs ahead of the touchdown by the time the stiffness motors need
-- (issue 16 item 2): lead = the longest over the joints of hrp2.stiffness_lead, from the
-- spring's stiffness at its free-stiffness rest (x2 mid-range, the MPCs' nominal) to the K*
-- the compliance stage gives at the standing posture (the landing's, before the run), at
-- the motor's rate and acceleration limits. The touchdown is predicted ballistic: a flight
-- of 2 v_to / g. K* is plugged at the release (lead_in_thrust=0), or, with lead_in_thrust=1
-- and a lead longer than the flight, at (touchdown - lead) in the unload or the thrust
-- before it (that phase split at that time, "<phase>_K", which then tracks K* too).
local stiffness_lead, lead_joint, flight_predicted, lead_wait = 0, nil, 2 * v_to / g0, nil
local K_start = {}  -- K* at the standing posture, and the springs' free-stiffness rest
if compliance and with_vsa then
  local K_star = compliance.K(now())
  for a, name in ipairs(joints) do
    local p = hrp2.actuator(name).parameters
    local K_rest = hrp2.stiffness_at_x2(hrp2.actuator(name), 0.5 * (p.x2_min + p.x2_max))
    local t = hrp2.stiffness_lead(name, K_rest, K_star[a])
    K_start[a] = {K_star[a], K_rest, t}
    if t > stiffness_lead then stiffness_lead, lead_joint = t, a end
  end
  lead_wait = flight_predicted - stiffness_lead  -- < 0: the command starts before the flight
  -- lead_in_thrust=0: at the release, not before. Commanded from the crouch (the knee's
  -- 0.88 s at 0.1 m/s) the knee's MPC trades its thrust torque for the stiffness (its thrust
  -- RMS 49.8 N m against 22.9) and a paced run with overruns did not take off. Not later
  -- either, when the lead fits in the flight: the closed-form lead has no margin for the
  -- compliance stage's 5 ms, the MPCs' slower-than-rate approach and the touchdown's
  -- earlier arrival (0.277 s against 0.286): plugged at (touchdown - lead), the AwAS legs
  -- took their 0.100 s lead's 720 -> 115 N m/rad and touched down 47 % above K*.
  if opt.lead_in_thrust ~= 1 then lead_wait = 0 end
end
local plug_K = compliance and with_vsa and {plug = {compliance_K, joint_stage.bank.K_ref}} or nil
local flight_exits = {{when = robot.contacts, sum = true, op = ">", value = 0, min = 0.05, to = "landing"},
                      {after = 0.8, to = "landing"}}
if plug_K and lead_wait >= 0 then
  -- at the release (lead_in_thrust=0, or a lead within the flight)
  flight[#flight + 1] = plug_K
  phases[#phases + 1] = {"flight", entry = flight, exits = flight_exits}
else
  if plug_K then
    -- before the flight: split the phase the lead reaches into (walking back from the
    -- flight), its last `need` seconds tracking K* too
    local need, i = -lead_wait, #phases
    while need > phases[i].after and i > 2 do
      need = need - phases[i].after
      i = i - 1
    end
    local p = phases[i]
    local head = math.max(p.after - need, 0)
    table.insert(phases, i + 1, {p[1] .. "_K", after = p.after - head, entry = {plug_K}})
    p.after = head
  end
  phases[#phases + 1] = {"flight", entry = flight, exits = flight_exits}
end
-- Landing: supports back, the CoM from its touchdown state (read at the flight's last
-- tick, one tick before the landing's first: time -dt) to standing at rest.
local landing = {{sot, "r_sole_active", true}, {sot, "l_sole_active", true}, {sot, "com_active", true},
                 {sot, "chest_active", true}, {sot, "momentum_active", true}, {posture, "kp", 100}, {posture, "kd", 20}}
for _, f in ipairs(flat) do landing[#landing + 1] = {sot, f .. "_active", false} end
if takeoff_bound then  -- the soles' force unbounded again (the input's default, +inf)
  for _, f in ipairs{"r_sole", "l_sole"} do landing[#landing + 1] = {unplug = sot[f .. "_max_normal_force"]} end
end
-- The stance's torque blended in from the flight's (land_blend; no weight on the first
-- stance solve, made on the impact's state: the soles still turning flat, heels down)
if opt.land_blend > 0 then landing[#landing + 1] = {call = {sot, "blend", opt.land_blend}} end
landing[#landing + 1] = {call = {com_path, "segment",
                                 sequence.fill({0, 0, 0}, {0, stand_com.out, 0}, {1, stand_com.out, 1}, {2, robot.com, 2}),
                                 sequence.fill({0, 0, 0}, {2, robot.com_velocity, 2}), sequence.read(stand_com.out), zero,
                                 sequence.time(-dt()), sequence.time(opt.land - dt())}}
phases[#phases + 1] = {"landing", entry = landing, after = opt.land + 0.2}
-- Stand (the final phase), the figures taken 0.6 s into it.
local rest = {}
if compliance and with_vsa then
  -- standing: the stiffness free again (unplugged, K_ref is its default NaN: free)
  rest[1] = {unplug = joint_stage.bank.K_ref}
end
phases[#phases + 1] = {"rest", entry = rest}
-- More jumps: the phases after the first stand again, named crouch2, thrust2, ..., each
-- rest but the last lasting `gap` before the next crouch.
local gap = 1.0
if opt.jumps ~= math.floor(opt.jumps) or opt.jumps < 1 then error("jumps must be a whole number >= 1, got " .. opt.jumps) end
local function renamed(p, name, suffix)
  local copy = {}
  for k, v in pairs(p) do copy[k] = v end
  copy[1] = name
  if p.exits and suffix then  -- exits to a named phase go to that phase's copy
    copy.exits = {}
    for e, x in ipairs(p.exits) do
      local c = {}
      for k, v in pairs(x) do c[k] = v end
      if c.to then c.to = c.to .. suffix end
      copy.exits[e] = c
    end
  end
  return copy
end
local one_jump = {}
for i = 2, #phases do one_jump[#one_jump + 1] = renamed(phases[i], phases[i][1]) end
for j = 2, opt.jumps do
  phases[#phases] = renamed(phases[#phases], phases[#phases][1])
  phases[#phases].after = gap
  for _, p in ipairs(one_jump) do phases[#phases + 1] = renamed(p, p[1] .. j, tostring(j)) end
end
local seq = sequence.new("phases", phases)
local t_rest = 0.6

-- One run: every phase at its longest (a flight of 0.8 s), and the rest's 0.6 s after it.
local sole0 = math.min(model.r_sole_placement(now())[3][4], model.l_sole_placement(now())[3][4])
local one_longest = 1.0 + T_thrust + 0.8 + opt.land + 0.2
local longest = 0.3 + opt.jumps * one_longest + (opt.jumps - 1) * gap + t_rest
local total_ticks = math.floor((longest + 1e-3) / dt() + 0.5)
local live_run  -- paced: split at 0.25 s (a split run gives the values of one run)
if opt.live == 1 then
  live_run = dofile("scripts/wholebody/live_run.lua").new{realtime = true, threads = opt.threads ~= 0,
                                                          helpers = math.tointeger(opt.helpers)}
  live_run:run(2500)
  live_run:steady(total_ticks - 2500)
elseif opt.live == 0 then
  run{ticks = total_ticks, helpers = math.tointeger(opt.helpers)}
else
  error("live must be 0 or 1, got " .. tostring(opt.live))
end
tracer:close()
force_tracer:close()

-- The phases' entry ticks, and the figures' phase starts (the onset belongs to the thrust).
local entered = sequence.entered(seq)
for _, name in ipairs{"stand", "crouch", "thrust", "flight", "landing", "rest"} do
  assert(entered[name], "the sequence did not reach phase " .. name .. " (now in " .. seq:current() .. ")")
end
local phase_at = {}
for _, p in ipairs{{"stand", "stand"}, {"crouch", "crouch"}, {"thrust", opt.onset > 0 and "onset" or "thrust"},
                   {"flight", "flight"}, {"landing", "landing"}, {"stand", "rest"}} do
  phase_at[#phase_at + 1] = {p[1], entered[p[2]] * dt()}
end
local end_tick = entered.rest + math.floor(t_rest / dt() + 0.5)  -- the end of the old run
local t_end = end_tick * dt()

-- Metrics from the traces: read each file once, up to the figures' end (the first jump's).
local function read_csv(path)
  local f = assert(io.open(path))
  local header = {}
  for name in f:read("l"):gmatch("[^,]+") do header[#header + 1] = name end
  local col = {}
  for i, name in ipairs(header) do col[name] = i end
  local rows = {}
  for line in f:lines() do
    local r = {}
    for x in line:gmatch("[^,]+") do r[#r + 1] = tonumber(x) end
    if r[col.tick] > end_tick then break end
    rows[#rows + 1] = r
  end
  f:close()
  return col, rows
end
local col, rows = read_csv(force_csv)
local fz_r, fz_l, tc, kc = col["robot.foot_wrenches[2]"], col["robot.foot_wrenches[8]"], col["time"], col["tick"]
-- At 10 kHz: the CoM's highest point (up to the end) and its lowest in the landing, the
-- link rates in the thrust (its end state included), the knee's spring at touchdown and
-- in the landing, and the state at the end.
local m = {com_max = -1e9, landing_min = 1e9, rates = {}, k_land_min = nil, k_touch = nil}
local thrust0 = entered[opt.onset > 0 and "onset" or "thrust"]
local cz, kk = col["robot.com[2]"], col["knee_stiffness.out[0]"]
local com_end, v_end, w_end, z_crouch_start
for _, r in ipairs(rows) do
  local tk = r[kc]
  if tk <= end_tick then m.com_max = math.max(m.com_max, r[cz]) end
  if tk >= entered.landing and tk < entered.rest then
    m.landing_min = math.min(m.landing_min, r[cz])
    if kk then m.k_land_min = math.min(m.k_land_min or 1e9, r[kk]) end
  end
  if tk >= thrust0 and tk <= entered.flight then
    for i, name in ipairs(rate_joints) do
      m.rates[name] = math.max(m.rates[name] or 0, math.abs(r[col[string.format("thrust_rates.out[%d]", i - 1)]]))
    end
  end
  if tk == entered.flight then m.v_takeoff_cmd = r[col["robot.com_velocity[2]"]] end
  if tk == entered.landing and kk then m.k_touch = r[kk] end
  if tk == entered.crouch - 1 then z_crouch_start = r[cz] end  -- what stand_com sampled
  if tk == end_tick then
    com_end, v_end = {}, {}
    for i = 1, 3 do
      com_end[i], v_end[i] = r[col[string.format("robot.com[%d]", i - 1)]], r[col[string.format("robot.com_velocity[%d]", i - 1)]]
    end
    w_end = r[fz_r] + r[fz_l]
  end
end
assert(com_end, "the force trace has no row at the end tick " .. end_tick)
local v_takeoff_cmd = m.v_takeoff_cmd
-- The standing CoM: stand_com's sample at the first crouch (a later jump samples again).
assert(z_crouch_start, "the force trace has no row at the crouch's deciding tick " .. (entered.crouch - 1))
local z_stand = z_crouch_start
local z_low = z_stand + opt.rise - opt.stroke

-- Metrics from the 10 kHz force trace: vertical ground force, the take-off and touchdown.
local peak_thrust, peak_land, t_lift, t_land = 0, 0, nil, nil
local t_thrust0 = phase_at[3][2]
-- the flight: the longest stretch after the thrust starts with every corner off the ground
local run_from, best = nil, 0
for _, r in ipairs(rows) do
  local tt = r[tc]
  local off = true
  for c = 0, 7 do if r[col["robot.contacts[" .. c .. "]"]] ~= 0 then off = false end end
  if tt >= t_thrust0 and off then
    run_from = run_from or tt
    if tt - run_from > best then best, t_lift, t_land = tt - run_from, run_from, tt + dt() end
  else
    run_from = nil
  end
end
m.airborne_max = best
-- the landing's force also as its 20 ms moving average: the 10 kHz peak is the impact of
-- the feet (the mass below the ankle springs on the ground's 2e5 N/m corners), the
-- average what decelerates the body
local window, sum, queue, peak_land_avg = math.floor(0.02 / dt() + 0.5), 0, {}, 0
for _, r in ipairs(rows) do
  local tt, fz = r[tc], r[fz_r] + r[fz_l]
  if t_lift and tt >= t_thrust0 and tt < t_lift then peak_thrust = math.max(peak_thrust, fz) end
  if t_land and tt >= t_land and tt < t_land + 0.3 then
    peak_land = math.max(peak_land, fz)
    queue[#queue + 1] = fz
    sum = sum + fz
    if #queue > window then sum = sum - queue[#queue - window] end
    if #queue >= window then peak_land_avg = math.max(peak_land_avg, sum / window) end
  end
end
local flight_time = (t_lift and t_land) and (t_land - t_lift) or 0

-- The ground forces against their cones, from the simulator's own contact forces (its
-- corners' point_forces, world axes, 10 kHz; not the whole-body stage's wrenches), from the
-- crouch's start to the end, on every sole that carries more than 2 % of the weight (below
-- it the ratios are noise, and the sole is landing or leaving):
--   friction  each corner's |f_t| / f_n (corners above 5 N), against the stage's pyramid
--             (0.5 on each axis with constrained=1) and the floor's mu (0.8: a corner at it
--             slips), and each sole's |f_t| / f_z;
--   CoP       each sole's centre of pressure, from its corners' normal forces at their
--             places in the sole (0.13 / -0.1 m along x, +-0.068 m along y; the rectangle
--             the stage's cone uses), and its least distance to the rectangle's edges.
--             Corner forces push only, so the CoP is inside the corners in contact, and on
--             an edge when a corner has lifted: the margin says how far the sole is from
--             tipping;
--   lifted    the time a loaded sole has a corner off the ground.
-- Two moments are apart, their corners' largest |f_t| / f_n in cone_edge_friction: the
-- touchdown's impact (its first 5 ms: the feet's momentum on the stiff corners, before the
-- whole-body stage's first solve with the soles back acts, 1 ms after the contact and 1 ms
-- later at the joints; its corners slip at the floor's mu) and the lift-off (from the
-- first corner off the ground after the thrust starts to the flight: the soles' last
-- newtons leaving; on the VSAs, whose torques follow the stage's ~10 ms late, the heels
-- leave first and the toes bounce off with 10-20 N for ~2 ms, sliding).
local corner_x, corner_y = {0.13, 0.13, -0.1, -0.1}, {0.068, -0.068, 0.068, -0.068}  -- front_left, _right, back_...
local half_x, half_y, centre_x = 0.115, 0.068, 0.015
local cone = {friction = 0, sole_friction = 0, cop_margin = math.huge, lifted = 0, rows = 0, edge_friction = 0}
local weight = mass * g0
local t_first_off  -- the lift-off's start
for _, r in ipairs(rows) do
  if t_lift and r[tc] >= t_thrust0 and r[tc] < t_lift then
    for c = 0, 7 do if r[col["robot.contacts[" .. c .. "]"]] == 0 then t_first_off = t_first_off or r[tc] end end
  end
end
cone.liftoff = t_lift and t_first_off and (t_lift - t_first_off) or 0
for _, r in ipairs(rows) do
  local tt = r[tc]
  local impact = t_land and tt >= t_land - 1e-9 and tt < t_land + 0.005 - 1e-9
  local liftoff = t_first_off and tt >= t_first_off - 1e-9 and tt < t_lift - 1e-9
  if impact or liftoff then
    for k = 0, 7 do
      local fx, fy, fn = r[col[string.format("robot.point_forces[%d]", 3 * k)]],
                         r[col[string.format("robot.point_forces[%d]", 3 * k + 1)]],
                         r[col[string.format("robot.point_forces[%d]", 3 * k + 2)]]
      if fn > 5 then cone.edge_friction = math.max(cone.edge_friction, math.sqrt(fx * fx + fy * fy) / fn) end
    end
  elseif r[kc] >= entered.crouch then
    for s = 0, 1 do
      local fz, mx, my, ft_x, ft_y, lifted, corner = 0, 0, 0, 0, 0, false, 0
      for c = 1, 4 do
        local k = 4 * s + c - 1
        local fx, fy, fn = r[col[string.format("robot.point_forces[%d]", 3 * k)]],
                           r[col[string.format("robot.point_forces[%d]", 3 * k + 1)]],
                           r[col[string.format("robot.point_forces[%d]", 3 * k + 2)]]
        fz, ft_x, ft_y = fz + fn, ft_x + fx, ft_y + fy
        mx, my = mx + fn * corner_x[c], my + fn * corner_y[c]
        if r[col["robot.contacts[" .. k .. "]"]] == 0 then lifted = true end
        if fn > 5 then corner = math.max(corner, math.sqrt(fx * fx + fy * fy) / fn) end
      end
      if fz > 0.02 * weight then
        cone.friction = math.max(cone.friction, corner)
        cone.rows = cone.rows + 1
        cone.sole_friction = math.max(cone.sole_friction, math.sqrt(ft_x * ft_x + ft_y * ft_y) / fz)
        local px, py = mx / fz - centre_x, my / fz
        cone.cop_margin = math.min(cone.cop_margin, half_x - math.abs(px), half_y - math.abs(py))
        if lifted then cone.lifted = cone.lifted + 1 end
      end
    end
  end
end
rows = nil

-- The CoM at take-off, its highest point, the drop at landing, the end.
local col1, rows1 = read_csv(csv)
local v_lift, z_lift = 0, 0
for _, r in ipairs(rows1) do
  if t_lift and r[col1["time"]] <= t_lift + 1e-9 then
    v_lift, z_lift = r[col1["robot.com_velocity[2]"]], r[col1["robot.com[2]"]]
  end
end
-- At 1 kHz (up to the end): whole-body stage faults (its 1 kHz ticks), the soles'
-- clearance while every corner is off the ground, and the compliance stage's K* and
-- achieved compliance at the end (held for its 50 ticks: the row of its last update).
m.sot_faults, m.clear = 0, -1e9
local k_tick = end_tick - end_tick % 50
local K_end, gamma_end = {}, {}
for _, r in ipairs(rows1) do
  local tk = r[col1["tick"]]
  if tk <= end_tick then
    if r[col1["sot.fault"]] ~= 0 then m.sot_faults = m.sot_faults + 1 end
    local off = true
    for c = 0, 7 do if r[col1["robot.contacts[" .. c .. "]"]] ~= 0 then off = false end end
    if off then
      m.clear = math.max(m.clear, math.min(r[col1["model.r_sole_placement[14]"]], r[col1["model.l_sole_placement[14]"]]) - sole0)
    end
  end
  if compliance and tk == k_tick then
    for a = 1, n do K_end[a] = r[col1[string.format("compliance.K[%d]", a - 1)]] end
    for i = 1, 6 do gamma_end[i] = r[col1[string.format("compliance.r_sole_gamma[%d]", (i - 1) * 7)]] end
  end
end

-- The take-off's torques (issue 16 item 6), on each leg joint, at 1 kHz (the whole-body
-- stage's rate). W: from 20 ms before the take-off starts (the unload with takeoff=ramp,
-- else the release) to 50 ms after the release; A: the 50 ms after the release, from two
-- whole-body periods after it (the first reference the flight's solve gives, through the
-- rate group's latency); S: the joint's largest |reference| in W (at least 1 N m), its
-- torque scale at take-off.
--   ref_ratio   the reference's peak |.| in A over its |.| at the last row before the
--               take-off starts (at least 1 N m): the reference's overshoot (1.1: 10 %)
--   ref_step    the reference's largest change between two rows of W [N m per ms]; over S
--               (step_share), the step's share of the joint's torque
--   overshoot   the actuators' (issue 16's 129 % and 133 % are 1 + this): how far the output
--               goes beyond the reference's range in A, over the reference's largest |.| in A
--               (at least 1 N m); over S: overshoot_share. 0 with ideal actuators
local takeoff = {}
do
  local t_start = (entered.unload or entered.flight) * dt()
  local t_release = entered.flight * dt()
  local a_from = t_release + 2 * wb_period * dt()
  local tau_col = with_vsa and "vsa.tau" or "robot.tau"
  local tcol = col1["time"]
  for a = 1, 12 do  -- the legs, r then l (hrp2.joints)
    local rc, oc = col1[string.format("sot.tau[%d]", a - 1)], col1[string.format("%s[%d]", tau_col, a - 1)]
    local j = {before = 0, scale = 1, step = 0, r_star = 0}
    local prev, ref_hi, ref_lo, out_hi, out_lo = nil, -math.huge, math.huge, -math.huge, math.huge
    for _, r in ipairs(rows1) do
      local tt = r[tcol]
      if tt < t_start - 1e-9 then j.before = r[rc] end
      if tt >= t_start - 0.02 - 1e-9 and tt <= t_release + 0.05 + 1e-9 then
        j.scale = math.max(j.scale, math.abs(r[rc]))
        if prev then j.step = math.max(j.step, math.abs(r[rc] - prev)) end
        prev = r[rc]
        if tt >= a_from - 1e-9 then
          if math.abs(r[rc]) > math.abs(j.r_star) then j.r_star = r[rc] end
          ref_hi, ref_lo = math.max(ref_hi, r[rc]), math.min(ref_lo, r[rc])
          out_hi, out_lo = math.max(out_hi, r[oc]), math.min(out_lo, r[oc])
          if math.abs(r[oc]) > math.abs(j.out_star or 0) then j.out_star = r[oc] end
        end
      end
    end
    j.ref_ratio = math.abs(j.r_star) / math.max(math.abs(j.before), 1)
    j.step_share = j.step / j.scale
    j.excess = math.max(out_hi - ref_hi, ref_lo - out_lo, 0)
    j.overshoot = j.excess / math.max(math.abs(j.r_star), 1)
    j.overshoot_share = j.excess / j.scale
    takeoff[a] = j
  end
end

-- The torques at the impact (the paper's Fig. 6): the largest reference and output in the
-- 50 ms after touchdown, and the output's delay (the lag, in 1 ms steps up to 40 ms, that
-- best aligns the output with the reference over the landing's first 0.2 s).
local function impact(a)
  local ref_col, out_col = col1[string.format("sot.tau[%d]", a - 1)],
                           col1[string.format("%s[%d]", with_vsa and "vsa.tau" or "robot.tau", a - 1)]
  local ref_v, out_v, first = {}, {}, nil
  for i, r in ipairs(rows1) do
    local tt = r[col1["time"]]
    if t_land and tt >= t_land and tt < t_land + 0.25 then
      first = first or i
      ref_v[#ref_v + 1], out_v[#out_v + 1] = r[ref_col], r[out_col]
    end
  end
  local peak_ref, peak_out = 0, 0
  for i = 1, math.min(50, #ref_v) do
    if math.abs(ref_v[i]) > math.abs(peak_ref) then peak_ref = ref_v[i] end
    if math.abs(out_v[i]) > math.abs(peak_out) then peak_out = out_v[i] end
  end
  local best_lag, best_err = 0, math.huge
  for lag = 0, 40 do
    local e = 0
    for i = 1, math.min(200, #ref_v - lag) do e = e + (out_v[i + lag] - ref_v[i]) ^ 2 end
    if e < best_err then best_lag, best_err = lag, e end
  end
  -- the RMS error over the 50 ms, and the delay between the 50 % crossings of the change
  -- from the touchdown's value to the reference's peak (linear between 1 ms samples)
  local n, sum = math.min(50, #ref_v), 0
  for i = 1, n do sum = sum + (out_v[i] - ref_v[i]) ^ 2 end
  local function crossing(v)
    local level = v[1] + 0.5 * (peak_ref - ref_v[1])
    local up = peak_ref > ref_v[1]
    for i = 2, n do
      if (up and v[i] >= level) or (not up and v[i] <= level) then
        return (i - 2 + (level - v[i - 1]) / (v[i] - v[i - 1])) * 1e-3
      end
    end
    return nil
  end
  local c_ref, c_out = crossing(ref_v), crossing(out_v)
  local delay50 = (c_ref and c_out) and (c_out - c_ref) or -1
  return peak_ref, peak_out, best_lag * 10 * dt(), math.sqrt(sum / math.max(n, 1)), delay50
end

-- The springs against K* at the touchdown (the paper's Fig. 7), one leg's six joints: the
-- relative error there, and the time after it until 90 % of that error is closed (-1: not
-- within the trace).
local function stiffness_at_touchdown(a)
  local K_col, ref_col = col1[string.format("vsa.stiffness[%d]", a - 1)], col1[string.format("compliance.K[%d]", a - 1)]
  local e0, t90
  for _, r in ipairs(rows1) do
    local tt = r[col1["time"]]
    if t_land and tt >= t_land - 1e-9 then
      local e = r[K_col] - r[ref_col]
      if not e0 then e0 = {e, r[ref_col]} elseif math.abs(e) <= 0.1 * math.abs(e0[1]) then
        t90 = tt - t_land
        break
      end
    end
  end
  if not e0 then return 0, -1 end
  return e0[1] / e0[2], t90 or -1
end

-- The figures, printed and recorded (scripts/metrics.lua) for the regression runs and
-- docs/results.md.
local record = figures.new(out, "jump")
local function result(name, v, unit, text) record:result(name, v, unit, text) end
result("z_stand", z_stand, "m", "standing CoM height")
result("t_lift", t_lift, "s", "take-off time")
result("z_lift", z_lift, "m", "CoM height at take-off")
result("v_lift", v_lift, "m/s", "CoM vertical speed at take-off")
result("v_thrust_end", v_takeoff_cmd, "m/s", "CoM vertical speed at the end of the thrust")
for _, name in ipairs(rate_joints) do result("rate_" .. name, m.rates[name], "rad/s", "highest link rate in the thrust") end
result("height_above_standing", m.com_max - z_stand, "m", "CoM max above standing")
result("height_above_takeoff", m.com_max - z_lift, "m", "CoM max above take-off")
result("foot_clearance", m.clear, "m", "highest sole above the ground")
result("flight_time", flight_time, "s", "every corner off the ground")
result("t_land", t_land, "s", "touchdown time")
result("peak_thrust_force", peak_thrust, "N", "vertical ground force, peak in the thrust")
result("peak_landing_force", peak_land, "N", "vertical ground force, peak at landing (10 kHz)")
result("peak_landing_force_20ms", peak_land_avg, "N", "the same averaged over 20 ms")
result("landing_drop", z_stand - m.landing_min, "m", "CoM below standing at landing")
result("end_offset", com_end[3] - z_stand, "m", "CoM height at the end from standing")
result("end_speed", math.sqrt(v_end[1] ^ 2 + v_end[2] ^ 2 + v_end[3] ^ 2), "m/s", "CoM speed at the end")
result("end_feet_force", w_end, "N", "vertical force on the feet at the end")
result("sot_faults", m.sot_faults, "", "whole-body stage faults")
do
  local worst = {overshoot = 1, ref_ratio = 1, step_share = 1, overshoot_share = 1}
  for a = 1, 12 do
    for k in pairs(worst) do if takeoff[a][k] > takeoff[worst[k]][k] then worst[k] = a end end
  end
  result("takeoff_ref_ratio", takeoff[worst.ref_ratio].ref_ratio, "",
         "take-off: the reference's peak after the release over its value before, worst leg joint")
  result("takeoff_ref_ratio_joint", worst.ref_ratio, "", "that joint (1-based, hrp2.joints)")
  result("takeoff_ref_step_share", takeoff[worst.step_share].step_share, "",
         "take-off: the reference's largest 1 ms change over the joint's torque scale, worst leg joint")
  result("takeoff_overshoot", takeoff[worst.overshoot].overshoot, "",
         "take-off: the output beyond the reference's range after the release over its peak, worst leg joint (0: none)")
  result("takeoff_overshoot_joint", worst.overshoot, "", "that joint (1-based, hrp2.joints)")
  result("takeoff_overshoot_share", takeoff[worst.overshoot_share].overshoot_share, "",
         "take-off: the same beyond-the-reference excess over the joint's torque scale, worst leg joint")
  for _, name in ipairs{"r_hip_pitch", "r_knee", "r_ankle_pitch"} do
    local t = takeoff[index_of(name)]
    result("takeoff_ref_ratio_" .. name, t.ref_ratio, "", "take-off: the reference's peak after the release over before")
    result("takeoff_ref_step_" .. name, t.step, "N m", "take-off: the reference's largest 1 ms change")
    result("takeoff_overshoot_" .. name, t.overshoot, "", "take-off: the output beyond the reference, over its peak")
    result("takeoff_overshoot_Nm_" .. name, t.excess, "N m", "take-off: the output beyond the reference's range")
  end
end
-- The whole-body reference's largest 1 ms change over every joint, around the take-off (W
-- above) and the landing (20 ms before the touchdown to 0.2 s after it).
local ref_steps = {takeoff = 0, takeoff_joint = 0, landing = 0, landing_joint = 0}
do
  local t_start = (entered.unload or entered.flight) * dt()
  local t_release = entered.flight * dt()
  local tcol, prev = col1["time"], nil
  for _, r in ipairs(rows1) do
    local tt = r[tcol]
    local phase = (tt >= t_start - 0.02 - 1e-9 and tt <= t_release + 0.05 + 1e-9) and "takeoff"
                  or (t_land and tt >= t_land - 0.02 - 1e-9 and tt <= t_land + 0.2 + 1e-9) and "landing" or nil
    local tau = {}
    for a = 1, n do tau[a] = r[col1[string.format("sot.tau[%d]", a - 1)]] end
    if phase and prev then
      for a = 1, n do
        local d = math.abs(tau[a] - prev[a])
        if d > ref_steps[phase] then ref_steps[phase], ref_steps[phase .. "_joint"] = d, a end
      end
    end
    prev = tau
  end
end
if opt.rate_torque_limits == 1 then
  result("ref_step_takeoff", ref_steps.takeoff, "N m", "take-off: the reference's largest 1 ms change, every joint")
  result("ref_step_takeoff_joint", ref_steps.takeoff_joint, "", "that joint (1-based, hrp2.joints)")
  result("ref_step_landing", ref_steps.landing, "N m", "landing: the reference's largest 1 ms change, every joint")
  result("ref_step_landing_joint", ref_steps.landing_joint, "", "that joint (1-based, hrp2.joints)")
end
result("landing_ref_step", ref_steps.landing, "N m", "landing: the reference's largest 1 ms change, every joint")
result("cone_friction_corner", cone.friction, "", "simulator: largest |f_t| / f_n of a loaded corner (floor mu 0.8)")
result("cone_friction_sole", cone.sole_friction, "", "simulator: largest |f_t| / f_z of a loaded sole")
result("cone_cop_margin", cone.cop_margin, "m", "simulator: least distance of a loaded sole's CoP to its edges")
result("cone_corner_lifted", cone.lifted * dt(), "s", "simulator: time a loaded sole had a corner off (summed over soles)")
result("cone_edge_friction", cone.edge_friction, "",
       "simulator: largest corner |f_t| / f_n in the touchdown's first 5 ms and the lift-off")
result("cone_liftoff", cone.liftoff, "s", "simulator: the lift-off, from the first corner off to the flight")
-- the verdict: no loaded corner at the floor's friction (slipping), no loaded sole tipping
local cone_held = cone.rows > 0 and cone.friction < 0.8 - 1e-3 and cone.cop_margin > 0 and cone.lifted == 0
result("cone_held", cone_held, "", "simulator: the loaded soles' forces inside the floor's cone, CoP inside, none tipping")
for i, p in ipairs(phase_at) do result(string.format("phase_%d_%s", i, p[1]), p[2], "s", "phase start") end
result("takeoff_start", (entered.unload or entered.flight) * dt(), "s", "the take-off's start: the unload (ramp) or the release")
result("thrust_acceleration", thrust_a, "m/s^2", "the thrust's constant CoM acceleration (before the unload)")
if opt.takeoff == "ramp" then
  result("unload_duration", opt.unload, "s", "the unload: the CoM's acceleration from the thrust's to -g")
  if unload_f0 then result("unload_bound_start", unload_f0, "N", "each sole's f_z bound at the unload's start (to 0)") end
  result("takeoff_blend", opt.blend, "s", "the whole-body torque's blend into the flight's tasks")
end
result("landing_blend", opt.land_blend, "s", "the whole-body torque's blend from the flight's into the stance's at landing")

print(string.format("jump (%s actuators%s): target %.3f m (take-off %.2f m/s over a %.3f m stroke in %.3f s)",
                    opt.actuators, compliance and ", landing compliance" or "", opt.height, v_to, opt.stroke, T_thrust))
print(string.format("  standing CoM %.4f m; crouched to %.4f m", z_stand, z_low))
print(string.format("  take-off at %.3f s: CoM %.4f m rising %.3f m/s (%.3f m/s at the end of the thrust)",
                    t_lift or -1, z_lift, v_lift, v_takeoff_cmd))
local rate_text = {}
for _, name in ipairs(rate_joints) do rate_text[#rate_text + 1] = string.format("%s %.1f", name, m.rates[name]) end
print(string.format("  thrust: highest link rates %s rad/s (the VSA motors' limit: AwAS %g, MACCEPA %g rad/s, docs/actuators.md)",
                    table.concat(rate_text, ", "), hrp2.actuator_sizes.AwAS.x1_rate_max, hrp2.actuator_sizes.MACCEPA.x1_rate_max))
print(string.format("  jump height: CoM max %.4f m above standing (%.4f m above take-off; ballistic from take-off " ..
                    "%.4f m); foot clearance %.4f m", m.com_max - z_stand, m.com_max - z_lift, v_lift ^ 2 / (2 * g0),
                    m.clear))
print(string.format("  flight: %.3f s with every corner off the ground (longest stretch %.3f s); touchdown at %.3f s",
                    flight_time, m.airborne_max, t_land or -1))
print(string.format("  ground force: peak %.0f N in the thrust (%.2f m g), %.0f N at landing (%.2f m g; %.0f N = %.2f m g " ..
                    "averaged over 20 ms)", peak_thrust, peak_thrust / (mass * g0), peak_land, peak_land / (mass * g0),
                    peak_land_avg, peak_land_avg / (mass * g0)))
print(string.format("  landing: CoM down to %.4f m, %.4f m below standing; end CoM %.4f m (%.4f from standing), " ..
                    "|v| %.4f m/s, feet carry %.1f N (m g %.1f N)", m.landing_min, z_stand - m.landing_min, com_end[3],
                    com_end[3] - z_stand, math.sqrt(v_end[1] ^ 2 + v_end[2] ^ 2 + v_end[3] ^ 2), w_end, mass * g0))
for _, name in ipairs{"r_hip_pitch", "r_knee", "l_hip_pitch", "l_knee"} do  -- the right leg (the paper's), and the left
  local r_peak, o_peak, delay, rms50, delay50 = impact(index_of(name))
  result("impact_ref_" .. name, r_peak, "N m", "largest torque reference in the 50 ms after touchdown")
  result("impact_out_" .. name, o_peak, "N m", "largest torque output in the 50 ms after touchdown")
  result("impact_delay_" .. name, delay, "s", "the output's lag behind the reference at landing")
  result("impact_rms_" .. name, rms50, "N m", "RMS torque error over the 50 ms after touchdown")
  result("impact_delay50_" .. name, delay50, "s", "delay between the 50 % crossings of the impact's rise (-1: none)")
  print(string.format("  impact torque %s: reference %.1f N m, output %.1f N m (%.0f %%), delay %.0f ms (50 %% " ..
                      "crossings: %.1f ms), RMS %.2f N m over 50 ms", name, r_peak, o_peak, 100 * o_peak / r_peak,
                      1000 * delay, 1000 * delay50, rms50))
end
local standing = not robot.diverged(now()) and math.abs(com_end[3] - z_stand) < 0.02 and
                 math.abs(w_end - mass * g0) < 0.05 * mass * g0
print(string.format("  the reference's largest 1 ms change, every joint: take-off %.2f N m (%s), landing %.2f N m (%s)",
                    ref_steps.takeoff, joints[ref_steps.takeoff_joint] or "-", ref_steps.landing,
                    joints[ref_steps.landing_joint] or "-"))
print(string.format("  ends standing: %s", standing and "yes" or "no"))
print(string.format("  ground forces inside their cones (the simulator's, loaded soles): %s", cone_held and "yes" or "no"))
result("ends_standing", standing, "", "standing at the end")
local faults = 0
if with_vsa then
  -- the tracking over the first jump's span; with more jumps over the last 10 s kept
  -- (the metrics keep 10 s: the first jump's samples are gone by the end)
  local t0, t1 = t_switch * dt(), t_end
  if opt.jumps > 1 then t0, t1 = now() * dt() - 10 + 0.01, now() * dt() end
  local rms, worst, worst_rms, iterations
  rms, worst, worst_rms, iterations, faults = hrp2.tracking(joint_stage, t0, t1)
  print(string.format("  torque tracking%s: RMS %.3f N m over all joints; worst %s %.3f N m; MPC iterations %.2f per " ..
                      "tick, faults %d", opt.jumps > 1 and " (the last 10 s)" or "", rms, joints[worst], worst_rms,
                      iterations, faults))
  result("torque_rms", rms, "N m", "joint torque tracking: RMS over the joints")
  result("torque_worst_joint", worst, "", "the joint that tracks worst (1-based, hrp2.joints)")
  result("torque_worst_rms", worst_rms, "N m", "its RMS")
  result("mpc_iterations", iterations, "", "MPC iterations per joint and tick")
  result("mpc_faults", faults, "", "MPC faults")
  -- the thrust: the first jump's, or with more jumps the last one's (in the 10 s kept)
  local thrust_at = phase_at[3][2]
  if opt.jumps > 1 then thrust_at = entered[(opt.onset > 0 and "onset" or "thrust") .. opt.jumps] * dt() end
  for _, name in ipairs{"r_hip_pitch", "r_knee", "r_ankle_pitch"} do
    local a = index_of(name)
    local e = metrics[a]:errors(thrust_at, thrust_at + T_thrust)
    print(string.format("    %s: RMS %.3f N m over the whole run, %.3f N m in the thrust", name,
                        metrics[a]:errors(t0, t1)[1], e[1]))
    result("torque_rms_" .. name, metrics[a]:errors(t0, t1)[1], "N m", "RMS torque error over the run")
    result("torque_rms_thrust_" .. name, e[1], "N m", "RMS torque error in the thrust")
  end
end
if compliance then
  local K = K_end
  local g = {{}, {}, {}, {}, {}}
  for i = 1, 5 do g[i][i] = gamma_end[i] end
  local parts = {}
  for _, name in ipairs{"r_hip_pitch", "r_knee", "r_ankle_pitch", "r_hip_roll", "r_ankle_roll"} do
    parts[#parts + 1] = string.format("%s %.0f", name, K[index_of(name)])
    result("K_ref_" .. name, K[index_of(name)], "N m/rad", "K* at the end")
  end
  result("r_sole_compliance_z", g[3][3], "m/N", "achieved r_sole compliance along z (ref 5e-4)")
  result("r_sole_compliance_rx", g[4][4], "rad/(N m)", "achieved r_sole compliance about x (ref 2.5e-5)")
  result("r_sole_compliance_ry", g[5][5], "rad/(N m)", "achieved r_sole compliance about y (ref 2.5e-5)")
  result("compliance_fault", compliance.fault(now()), "", "the compliance stage's fault flag")
  print(string.format("  landing compliance: K* %s N m/rad; r_sole compliance z %.2e m/N (ref 5.0e-4), " ..
                      "rx %.2e ry %.2e rad/(N m) (ref 2.5e-5); fault %s", table.concat(parts, ", "), g[3][3], g[4][4],
                      g[5][5], tostring(compliance.fault(now()))))
  if with_vsa then
    local kn = index_of("r_knee")
    print(string.format("  r_knee spring stiffness: %.0f N m/rad at touchdown (K* %.0f), lowest %.0f in the landing",
                        m.k_touch or -1, K[kn], m.k_land_min or -1))
    result("K_touchdown_r_knee", m.k_touch, "N m/rad", "r_knee spring stiffness at touchdown")
    result("K_landing_min_r_knee", m.k_land_min, "N m/rad", "lowest r_knee spring stiffness in the landing")
    local leg = {}
    for j = 1, 6 do
      local e, t90 = stiffness_at_touchdown(j)
      result("K_error_touchdown_" .. joints[j], 100 * e, "%", "spring stiffness against K* at touchdown")
      result("K_time90_" .. joints[j], t90, "s", "time after touchdown to close 90 % of that error (-1: not in the run)")
      leg[#leg + 1] = string.format("%s %+.0f %% (%s)", joints[j], 100 * e, t90 >= 0 and string.format("%.0f ms", 1e3 * t90)
                                    or "not closed")
    end
    print("  springs against K* at touchdown (90 % closed after): " .. table.concat(leg, ", "))
  end
end
if landing_torque then
  -- the prediction against what the landing asked (the reference's largest |tau| in the
  -- 0.2 s after the touchdown), and what the springs do with it: K* at touchdown against
  -- the exact bound (hrp2.torque_bound: the spring carries tau at delta_max), and the
  -- deflection at which the spring at that K* carries the predicted torque (the model's
  -- torque map, hrp2.spring_deflection) against delta_max
  result("landing_load_factor", landing_torque.n, "", "predicted landing ground force over m g")
  result("landing_drop_predicted", landing_torque.drop, "m", "predicted CoM stopping distance after touchdown")
  result("landing_knee_factor", landing_torque.knee_factor, "", "the knees' lever, folded over standing")
  local parts = {}
  for _, name in ipairs{"r_hip_pitch", "r_knee", "r_ankle_pitch"} do
    local a = index_of(name)
    local tcol, rcol, kcol = col1["time"], col1[string.format("sot.tau[%d]", a - 1)], col1[string.format("compliance.K[%d]", a - 1)]
    local asked, K_td = 0, nil
    for _, r in ipairs(rows1) do
      local tt = r[tcol]
      if t_land and tt >= t_land - 1e-9 and tt <= t_land + 0.2 + 1e-9 then
        asked = math.max(asked, math.abs(r[rcol]))
        K_td = K_td or r[kcol]
      end
    end
    local pred, delta = landing_torque.tau[a], hrp2.deflection_limit(name)
    local deflection = hrp2.spring_deflection(name, K_td or 0, pred)
    result("landing_torque_pred_" .. name, pred, "N m", "predicted landing torque (n |tau_stand|)")
    result("landing_torque_asked_" .. name, asked, "N m", "largest |reference| in the 0.2 s after touchdown")
    result("landing_K_bound_" .. name, hrp2.torque_bound(name, pred), "N m/rad",
           "the torque bound: the least K whose spring carries the predicted torque at its deflection limit")
    result("landing_deflection_" .. name, deflection, "rad", "deflection carrying the predicted torque at K* (touchdown)")
    parts[#parts + 1] = string.format("%s %.1f (asked %.1f) N m, K* %.0f >= %.0f, carried at %.3f rad (limit %.3f)",
                                      name, pred, asked, K_td or -1, hrp2.torque_bound(name, pred), deflection, delta)
  end
  print(string.format("  landing torque predicted (load factor %.2f, drop %.3f m, knee lever x%.2f at %.2f rad): %s",
                      landing_torque.n, landing_torque.drop, landing_torque.knee_factor, landing_torque.knee_q or 0,
                      table.concat(parts, "; ")))
end
if compliance and with_vsa then
  local name = joints[lead_joint]
  result("stiffness_lead", stiffness_lead, "s", "K* commanded this long before the predicted touchdown (travel / rate)")
  result("stiffness_lead_joint", lead_joint, "", "the joint whose stiffness motor needs the longest (1-based, hrp2.joints)")
  result("flight_predicted", flight_predicted, "s", "the ballistic flight the lead is counted back from (2 v_to / g)")
  local kn = index_of("r_knee")
  print(string.format("  stiffness lead: %.3f s (%s: K %.0f -> %.0f N m/rad at its motor's rate) before the predicted " ..
                      "touchdown, %.3f s after the release (ballistic flight %.3f s%s); r_knee K %.0f -> %.0f in %.3f s",
                      stiffness_lead, name, K_start[lead_joint][2], K_start[lead_joint][1], lead_wait, flight_predicted,
                      lead_wait < 0 and ": before the flight, in the thrust" or "", K_start[kn][2], K_start[kn][1],
                      K_start[kn][3]))
end
print(string.format("  whole-body stage faults: %d", m.sot_faults))
do
  local parts = {}
  for _, name in ipairs{"r_hip_pitch", "r_knee", "r_ankle_pitch"} do
    local t = takeoff[index_of(name)]
    parts[#parts + 1] = string.format("%s %.1f -> %.1f N m (%.0f %%; largest 1 ms change %.1f N m, %.0f %% of %.1f), " ..
                                      "output peak %.1f, %.1f N m beyond (%.0f %%, %.0f %% of %.1f)", name, t.before,
                                      t.r_star, 100 * t.ref_ratio, t.step, 100 * t.step_share, t.scale, t.out_star or 0,
                                      t.excess, 100 * t.overshoot, 100 * t.overshoot_share, t.scale)
  end
  print(string.format("  take-off (%s): reference before -> peak after the release %s", opt.takeoff, table.concat(parts, "; ")))
  print(string.format("  ground forces (simulator, loaded soles from the crouch on; the impact's first 5 ms and the " ..
                      "lift-off's %.1f ms apart): corner |f_t|/f_n <= %.3f (floor mu 0.8), sole <= %.3f; CoP >= " ..
                      "%.1f mm inside the sole; a corner off a loaded sole %.1f ms; apart, corners up to %.3f",
                      1e3 * cone.liftoff, cone.friction, cone.sole_friction, 1e3 * cone.cop_margin,
                      1e3 * cone.lifted * dt(), cone.edge_friction))
end
local phases = {}
for _, p in ipairs(phase_at) do phases[#phases + 1] = string.format("%s %.3f", p[1], p[2]) end
print("  phases (s): " .. table.concat(phases, ", "))

local rk, rh = index_of("r_knee") - 1, index_of("r_hip_pitch") - 1
local tau_name = with_vsa and "vsa.tau" or "robot.tau"
local panels = {"robot.com[2],com_path.p[2]=CoM z [m]",
                "robot.foot_wrenches[2],robot.foot_wrenches[8]=vertical ground force r, l [N]",
                string.format("sot.tau[%d],%s[%d]=r_knee torque ref, actual [N m]", rk, tau_name, rk),
                string.format("sot.tau[%d],%s[%d]=r_hip_pitch torque ref, actual [N m]", rh, tau_name, rh)}
if vsa then
  panels[#panels + 1] = string.format("vsa.stiffness[%d],vsa.stiffness[%d]%s=stiffness r_hip_pitch, r_knee [N m/rad]",
                                      rh, rk, compliance and string.format(",compliance.K[%d],compliance.K[%d]", rh, rk) or "")
end
if live_run then
  local live_figures = live_run:report(string.format("the jump (%s actuators%s)", opt.actuators,
                                                     compliance and ", landing compliance" or ""))
  print("reproducible: " .. live_figures.reproducible_text)
  live_run:record(record, live_figures)
end
record:write()
local plotted = os_util.plot(csv, png, string.format("Vertical jump (%s actuators)", opt.actuators), panels)
print("wrote " .. csv .. ", " .. force_csv .. (plotted and (" and " .. png) or " (no plot)"))

assert(not robot.diverged(now()), "the simulation diverged")
assert(m.airborne_max > 0.1, string.format("no flight phase: every corner off the ground for at most %.3f s",
                                            m.airborne_max))
assert(math.abs(com_end[3] - z_stand) < 0.02, string.format("the robot did not end standing (CoM %.4f m from standing)",
                                                            com_end[3] - z_stand))
assert(math.abs(w_end - mass * g0) < 0.05 * mass * g0, "the feet do not carry the robot at the end")
assert(faults == 0, faults .. " MPC faults")
