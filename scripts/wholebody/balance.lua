-- The paper's two-stage controller closing the loop on the HRP-2-sized humanoid: the
-- whole-body stage (SotTorqueSolver: contact-consistent inverse dynamics with a strict
-- hierarchy, at 1 kHz) computes the joint torques that hold the centre of mass, the
-- chest orientation and the posture; the joint stage (a VsaMpcBank: one MPC per joint,
-- 10 kHz) makes 30 simulated VSAs (VsaActuatorArray) produce them on the whole-body
-- simulator; a lateral push on the waist is rejected.
--
--   simulator q, v --> RobotDynamics --> TaskFeatures --> SotTorqueSolver (1 kHz)
--        ^                                                   | tau (30)
--        |                                                   v
--   VsaActuatorArray.tau <-- VsaMpcBank (30 MPCs, 10 kHz) <-- tau
--
-- The whole-body stage (`stage=`):
--   best (the default)  the stage that holds the largest push (docs/hqp.md sec. 6.16): the
--                       constrained stage below with the diamond CoP region
--                       (cop_region=diamond, min_corner_force=7.5), 40 N at least per sole
--                       (min_normal_force=40), the capture-point CoM law with the angular
--                       momentum damped (capture_point, cp_margin=0.022, angular_momentum=3)
--                       and the CoM kept viable (com_viability): the push sweep's
--                       capture_point_am_diamond_light_viability. Each piece off by an
--                       option: capture_point=0 (the CoM's PD; the angular momentum off with
--                       it), angular_momentum=0 (the chest's level back), diamond=0 (the
--                       sole rectangle's CoP rows; cop_region=rectangle likewise),
--                       com_viability=0, min_normal_force=0; any of the options below sets
--                       that piece instead.
--   constrained         the constrained stage alone, its wrench cones (`constrained` is
--                       the same): each piece above only where asked.
--   equality            the equality-only hierarchy, balance.lua's default before session
--                       16 (it topples under the 80 N push; the compliance, first_order and
--                       wholebody_hz options are the only ones it takes).
--
-- Phases: 1 s settling on ideal torque sources (the joint PD of stand_vsa.lua); the VSAs
-- take over at rest at the whole-body stage's torques (rest_at_torque); `push` seconds
-- later a `force` N push along y on the waist for 0.1 s; the run ends `seconds` after the
-- switch.
--
-- With `compliance` (4th argument), the inverse-compliance stage (ComplianceSolver, at
-- 200 Hz) also runs: both soles as support, the waist's compliance reference soft along z
-- (1/k_z) and stiff otherwise, each joint's stiffness bounded by its actuator's range; its
-- K = 1/Gamma goes to the MPCs' K_ref, so the springs track stiffness and torque.
-- With `first_order`, the MPCs see the 1 kHz torques extrapolated with their last slope
-- instead of held (hrp2.joint_stage's hold option). With `wholebody_hz=200`, the whole-body
-- stage runs at the paper's 200 Hz (5 ms latency) instead of 1 kHz.
-- With `constrained` (or stage=constrained, or by default), the whole-body stage is SotTorqueSolver's constrained mode (the
-- hierarchical QP with a wrench cone per sole: friction 0.5, inside the simulator's 0.8
-- circular cone; HRP-2's sole; docs/hqp.md sec. 6); sot.f and sot.status are traced.
-- min_normal_force=N sets its f_z >= N on each sole (default 0); sole_margin=m keeps its CoP
-- bound m inside every edge of the sole (the rectangle shrunk by 2 m; default 0);
-- sole_margin_x=m sets the front and back edges' apart (default: sole_margin);
-- regularisation=wrench makes its last level w = 0 instead of tau = 0;
-- regularisation=torque_and_moments adds each sole's moments at its centre, weighted by
-- moment_weight=w (default 0.1), to tau = 0. cop_region=diamond keeps each sole's CoP in
-- the diamond |p_x|/X + |p_y|/Y <= 1 instead of the rectangle (every corner of a rigid
-- foot on 4 springs down), and min_corner_force=N keeps each of those corner forces >= N
-- (docs/hqp.md sec. 6.13).
-- With `capture_point` (or capture_point=k, the capture point's rate k in 1/s, default
-- 10), the CoM task's reference acceleration comes from a CapturePointCom (the capture
-- point driven back inside the support, the CoP it asks for clamped to the soles' box less
-- cp_margin=m metres, default 0.02; docs/hqp.md sec. 6.9) instead of the CoM's PD; with
-- angular_momentum=k as well, the chest's level holds the angular momentum (L' = -k L) and
-- the law keeps the CoP put while it is damped. On the constrained stage the law's box is
-- also kept cp_reach_margin=m (default 0.002; 0: not) inside the CoP the soles' cones can
-- give (capture.cop_reach, docs/hqp.md sec. 6.19): a CoP asked on that edge leaves the
-- angular momentum's level infeasible by rounding, and its least-squares answer swings the
-- soles' internal forces (a 2 ms, 18 N m pulse on both hip pitches at 150 N).
-- With `contact_check`, the simulator's contact data (corner forces and contacts, each
-- sole's tangential displacement) are traced to <out_dir>/contacts.csv and judged
-- (scripts/wholebody/push_contact.lua: tipping, slipping): extra figures in the metrics,
-- which scripts/wholebody/push_sweep.lua reads. Both default off (the goldens' runs).
-- With `com_viability` (or com_viability=h, the horizon in s, default 1e-3; needs constrained),
-- the CoM's x, y acceleration is bounded so that, held h, the capture point stays cp_margin
-- inside the soles' box (hrp2.com_viability_task, docs/hqp.md sec. 6.14), below the joint
-- limits and above the CoM task.
-- With `joint_limits` (or joint_limits=a_max, the braking each joint counts on, default
-- 40 rad/s^2; needs constrained), the joints' position limits are acceleration bounds
-- above every task (hrp2.joint_limit_task, docs/hqp.md sec. 6.10), each acceleration taken
-- as held limit_horizon=s (default 0.01: the joint stage's lag). tight_limit=joint:rad sets
-- that joint's limits rad either side of where it stands at the switch, and
-- posture_step=joint:rad moves its posture reference by rad with the push: the closest
-- approach to those limits, on the simulator's angles, is in the metrics.
-- With `rate_torque_limits` (needs constrained), each joint's torque is bounded by what its
-- VSA can reach within the stage's period and latency at its motors' rate limits
-- (hrp2.rate_torque_limits, docs/hqp.md sec. 6.12); vsa.torque_lower/upper are traced and
-- the reference's largest 1 ms step is in the metrics (with or without it: `torque_steps`).
-- rate_horizon=s (implies rate_torque_limits) sets the reach's horizon instead of the
-- stage's period + latency (2 ms at 1 kHz). rate_yield (implies rate_torque_limits): where the
-- bounds and the cones cannot both hold the cones win (SotTorqueSolver.torque_bounds_yield).
--
--   sotvsa scripts/wholebody/balance.lua [out_dir] [seconds] [force] [compliance] [first_order] [wholebody_hz=Hz] [stage=best|constrained|equality] [constrained] [diamond=0] [capture_point[=k|0]] [cp_margin=m] [cp_reach_margin=m] [min_normal_force=N] [sole_margin=m] [sole_margin_x=m] [regularisation=wrench|torque_and_moments] [moment_weight=w] [cop_region=diamond|rectangle] [min_corner_force=N] [angular_momentum=k|0] [contact_check] [com_viability[=h|0]] [joint_limits[=a_max]] [limit_horizon=s] [tight_limit=joint:rad] [posture_step=joint:rad] [rate_torque_limits] [rate_horizon=s] [rate_yield] [torque_rate=N m/s|actuators|off] [torque_steps]
-- writes <out_dir>/balance.csv and balance.png, prints the stance, the CoM excursion and
-- the torque tracking, and fails (non-zero exit) if the robot falls or an MPC faults.
local args = dofile("scripts/args.lua").of(arg,
  "usage: sotvsa scripts/wholebody/balance.lua [out_dir] [seconds] [force] [compliance] [first_order] [wholebody_hz=Hz] [stage=best|constrained|equality] [constrained] [diamond=0] [capture_point[=k|0]] [cp_margin=m] [cp_reach_margin=m] [min_normal_force=N] [sole_margin=m] [sole_margin_x=m] [regularisation=wrench|torque_and_moments] [moment_weight=w] [cop_region=diamond|rectangle] [min_corner_force=N] [angular_momentum=k|0] [contact_check] [com_viability[=h|0]] [joint_limits[=a_max]] [limit_horizon=s] [tight_limit=joint:rad] [posture_step=joint:rad] [rate_torque_limits] [rate_horizon=s] [rate_yield] [torque_rate=N m/s|actuators|off] [torque_steps]")
local out = args.string(1, "out")
local seconds = args.number(2, 1.0, "seconds")
local force = args.number(3, 40.0, "force [N]")
local with_compliance, hold, wholebody_hz, constrained = false, "zero_order", 1000, nil
-- nil: not given (stage=best fills it in), false: given as off (=0)
local stage = nil
local cp_gain, cp_margin, min_normal_force, sole_margin, contact_check = nil, nil, nil, nil, false
local am_gain, sole_margin_x, regularisation, rate_torque_limits, torque_steps = nil, nil, nil, false, false
local rate_horizon, rate_yield, torque_rate = nil, false, nil
local moment_weight, cop_region, min_corner_force = nil, nil, nil
local joint_limits, tight_joint, tight_rad, step_joint, step_rad, limit_horizon = nil, nil, nil, nil, nil, nil
local com_viability = nil
local cp_reach_margin = nil
for i = 4, (arg and #arg or 0) do
  local hz = arg[i]:match("^wholebody_hz=(.+)$")
  local key, value = arg[i]:match("^([%w_]+)=(.+)$")
  if key == "stage" and (value == "best" or value == "constrained" or value == "equality") then
    if stage and stage ~= value then args.fail("stage=%s after stage %s: give one stage", value, stage) end
    stage = value
  elseif arg[i] == "capture_point" then
    cp_gain = 10.0
  elseif arg[i] == "capture_point=0" then
    cp_gain = false
  elseif arg[i] == "angular_momentum=0" then
    am_gain = false
  elseif arg[i] == "com_viability=0" then
    com_viability = false
  elseif arg[i] == "diamond=0" then
    cop_region = "rectangle"
  elseif arg[i] == "diamond=1" or arg[i] == "diamond" then
    cop_region = "diamond"
  elseif key == "capture_point" and tonumber(value) and tonumber(value) > 0 then
    cp_gain = tonumber(value)
  elseif key == "cp_margin" and tonumber(value) and tonumber(value) >= 0 then
    cp_margin = tonumber(value)
  elseif key == "cp_reach_margin" and tonumber(value) and tonumber(value) >= 0 then
    cp_reach_margin = tonumber(value)
  elseif key == "min_normal_force" and tonumber(value) and tonumber(value) >= 0 then
    min_normal_force = tonumber(value)
  elseif key == "sole_margin" and tonumber(value) and tonumber(value) >= 0 and tonumber(value) < 0.068 then
    sole_margin = tonumber(value)
  elseif key == "angular_momentum" and tonumber(value) and tonumber(value) > 0 then
    am_gain = tonumber(value)
  elseif key == "sole_margin_x" and tonumber(value) and tonumber(value) >= 0 and tonumber(value) < 0.115 then
    sole_margin_x = tonumber(value)
  elseif key == "regularisation" and (value == "wrench" or value == "torque" or value == "torque_and_moments") then
    regularisation = value
  elseif key == "moment_weight" and tonumber(value) and tonumber(value) >= 0 then
    moment_weight = tonumber(value)
  elseif key == "cop_region" and (value == "diamond" or value == "rectangle") then
    cop_region = value
  elseif key == "min_corner_force" and tonumber(value) and tonumber(value) >= 0 then
    min_corner_force = tonumber(value)
  elseif arg[i] == "com_viability" then
    com_viability = {horizon = 1e-3}
  elseif key == "com_viability" and tonumber(value) and tonumber(value) > 0 then
    com_viability = {horizon = tonumber(value)}
  elseif arg[i] == "joint_limits" then
    joint_limits = {a_max = 40}
  elseif key == "joint_limits" and tonumber(value) and tonumber(value) > 0 then
    joint_limits = {a_max = tonumber(value)}
  elseif key == "limit_horizon" and tonumber(value) and tonumber(value) > 0 then
    limit_horizon = tonumber(value)
  elseif key == "posture_step" and value:match("^[%w_]+:[%d.eE+-]+$") and tonumber(value:match(":(.+)$")) then
    step_joint, step_rad = value:match("^([%w_]+):(.+)$")
    step_rad = tonumber(step_rad)
  elseif key == "tight_limit" and value:match("^[%w_]+:[%d.eE+-]+$") and tonumber(value:match(":(.+)$")) > 0 then
    tight_joint, tight_rad = value:match("^([%w_]+):(.+)$")
    tight_rad = tonumber(tight_rad)
  elseif arg[i] == "contact_check" then
    contact_check = true
  elseif arg[i] == "rate_torque_limits" then
    rate_torque_limits, torque_steps = true, true
  elseif key == "rate_horizon" and tonumber(value) and tonumber(value) > 0 then
    rate_torque_limits, torque_steps, rate_horizon = true, true, tonumber(value)
  elseif arg[i] == "rate_yield" then
    rate_torque_limits, torque_steps, rate_yield = true, true, true
  elseif arg[i] == "torque_steps" then
    torque_steps = true
  elseif key == "torque_rate" and (value == "off" or value == "actuators" or (tonumber(value) and tonumber(value) > 0)) then
    torque_rate = tonumber(value) or value
  elseif arg[i] == "compliance" then
    with_compliance = true
  elseif arg[i] == "first_order" then
    hold = "first_order"
  elseif hz and tonumber(hz) then
    wholebody_hz = tonumber(hz)
  elseif arg[i] == "constrained" then
    if stage and stage ~= "constrained" then args.fail("'constrained' after stage=%s: give one stage", stage) end
    stage = "constrained"
  else
    args.fail("arguments after the 3rd can only be 'compliance', 'first_order', 'wholebody_hz=<Hz>', " ..
              "'stage=best|constrained|equality', 'constrained', 'diamond=0|1', 'capture_point[=k > 0 | 0]', " ..
              "'cp_margin=<m >= 0>', 'cp_reach_margin=<m >= 0>', 'min_normal_force=<N >= 0>', " ..
              "'sole_margin=<m in [0, 0.068)>', 'sole_margin_x=<m in [0, 0.115)>', 'regularisation=wrench|torque|torque_and_moments', " ..
              "'moment_weight=<w >= 0>', 'cop_region=diamond|rectangle', 'min_corner_force=<N >= 0>', " ..
              "'angular_momentum=<k > 0 | 0>', 'com_viability[=<h > 0 | 0>]', 'joint_limits[=<a_max > 0>]', 'limit_horizon=<s > 0>', " ..
              "'tight_limit=<joint>:<rad > 0>', 'posture_step=<joint>:<rad>', 'rate_torque_limits', 'rate_horizon=<s > 0>', 'rate_yield', 'torque_rate=<N m/s > 0>|actuators|off', 'torque_steps' or " ..
              "'contact_check', got '%s'.", arg[i])
  end
end
-- The default stage: the push sweep's best (docs/hqp.md sec. 6.16), each piece not given
-- set as there; what was given, on or off, stays.
stage = stage or "best"
if stage == "best" then
  if cp_gain == nil then cp_gain = 10.0 end
  if am_gain == nil and cp_gain then am_gain = 3.0 end
  if cp_margin == nil then cp_margin = 0.022 end
  if cop_region == nil then cop_region = "diamond" end
  if min_corner_force == nil and cop_region == "diamond" then min_corner_force = 7.5 end
  if min_normal_force == nil then min_normal_force = 40 end
  if com_viability == nil then com_viability = {horizon = 1e-3} end
end
cp_gain, am_gain, com_viability = cp_gain or nil, am_gain or nil, com_viability or nil  -- off: as not given
cp_margin = cp_margin or 0.02
if stage ~= "equality" then constrained = {friction = 0.5} end
if (min_normal_force or sole_margin or sole_margin_x or regularisation or moment_weight or cop_region or min_corner_force)
    and not constrained then
  args.fail("min_normal_force=, sole_margin=, sole_margin_x=, regularisation=, moment_weight=, cop_region=, diamond= and " ..
            "min_corner_force= are the constrained stage's: not with stage=equality")
end
if moment_weight and regularisation ~= "torque_and_moments" then
  args.fail("moment_weight=%g weighs the soles' moments of regularisation=torque_and_moments: give that too", moment_weight)
end
if min_corner_force and cop_region ~= "diamond" then
  args.fail("min_corner_force=%g bounds the corner forces of cop_region=diamond: give that too", min_corner_force)
end
if joint_limits and not constrained then args.fail("joint_limits are bounds: they need the constrained stage, not stage=equality") end
if com_viability and not constrained then args.fail("com_viability is bounds: it needs the constrained stage, not stage=equality") end
if com_viability then com_viability.margin = cp_margin end  -- the capture point's box: the law's
if rate_torque_limits and not constrained then args.fail("rate_torque_limits are bounds: they need the constrained stage, not stage=equality") end
if torque_rate and not constrained then args.fail("torque_rate=%s is the constrained stage's level: not with stage=equality", tostring(torque_rate)) end
if joint_limits then
  joint_limits.tight = tight_joint and {tight_joint, tight_rad} or nil
  -- how long the bound assumes an acceleration is held: the joint stage's lag, not only the
  -- stage's period, decides it (docs/hqp.md sec. 6.10)
  joint_limits.dt = limit_horizon or 0.01
end
if am_gain and not cp_gain then args.fail("angular_momentum=%g needs 'capture_point' (it replaces the chest's level)", am_gain) end
if cp_reach_margin and not (cp_gain and constrained) then
  args.fail("cp_reach_margin=%g keeps the capture-point law's box inside the constrained stage's CoP reach: it needs " ..
            "'capture_point' and the constrained stage", cp_reach_margin)
end
if regularisation then constrained.regularisation = regularisation end
if moment_weight then constrained.moment_weight = moment_weight end
if cop_region then constrained.cop_region = cop_region end
if min_corner_force then constrained.min_corner_force = min_corner_force end
if min_normal_force then constrained.min_normal_force = min_normal_force end
if sole_margin or sole_margin_x then  -- HRP-2's sole, 0.23 x 0.136 m (SotTorqueSolver's defaults), shrunk
  constrained.sole_length = 0.23 - 2 * (sole_margin_x or sole_margin)
  constrained.sole_width = 0.136 - 2 * (sole_margin or 0)
end
do  -- what the stage is, in one line
  local pieces = {}
  if constrained then
    pieces[#pieces + 1] = (cop_region == "diamond" and string.format("diamond CoP rows (corners >= %g N)", min_corner_force or 0)
                           or "rectangle CoP rows")
    if min_normal_force then pieces[#pieces + 1] = string.format("f_z >= %g N per sole", min_normal_force) end
  end
  if cp_gain then pieces[#pieces + 1] = string.format("capture-point law (box %g m inside)", cp_margin) end
  if am_gain then pieces[#pieces + 1] = string.format("angular momentum L' = -%g L", am_gain) end
  if com_viability then pieces[#pieces + 1] = string.format("CoM viability (h %g s)", com_viability.horizon) end
  print(string.format("whole-body stage: %s%s", stage, #pieces > 0 and (": " .. table.concat(pieces, ", ")) or ""))
end
if seconds < 0.5 then error(string.format("seconds must be >= 0.5 (the push is at 0.3 s for 0.1 s), got %g", seconds), 0) end
local k_z = 20000.0  -- the waist's vertical stiffness reference [N/m]
local push_at = 0.3
local os_util = dofile("scripts/os_util.lua")
local metrics = dofile("scripts/metrics.lua")
os_util.mkdir(out)
dt(1e-4)


local hrp2 = dofile("scripts/wholebody/hrp2.lua")
hrp2.load_plugins()
-- the torque-rate level (docs/hqp.md sec. 6.14): on by default in the constrained stage;
-- off gives the exact lexicographic optimum, actuators each joint's rate from its actuator
if torque_rate == "off" then constrained.torque_rate = {}
elseif torque_rate == "actuators" then constrained.torque_rate = hrp2.actuator_torque_rates(1 / wholebody_hz)
elseif torque_rate then constrained.torque_rate = {torque_rate} end
local joints, n = hrp2.joints, #hrp2.joints

-- Settle on torque sources (hrp2.settle), then the two stages on the VSAs, with the
-- compliance stage if asked (hrp2.balance_controller).
-- With capture_point, the rate groups are made here, once the law is in the whole-body stage.
local wholebody_period = hrp2.wholebody_period(wholebody_hz)
local groups_here = nil  -- nil: balance_controller makes them
if cp_gain then groups_here = false end
local c = hrp2.balance_controller{seconds = seconds, hold = hold, compliance = with_compliance, k_z = k_z,
                                  wholebody_period = wholebody_period, constrained = constrained,
                                  joint_limits = joint_limits, rate_groups = groups_here, com_viability = com_viability,
                                  rate_torque_limits = rate_torque_limits and
                                    (rate_horizon and math.floor(rate_horizon / 1e-4 + 0.5) or 2 * wholebody_period) or nil,
                                  rate_yield = rate_yield}
local robot, model, sot, com = c.robot, c.model, c.sot, c.com
local cp
if cp_gain then
  local capture = dofile("scripts/wholebody/capture_point.lua")
  local boxes
  cp, boxes = capture.com_law(c, {gain = cp_gain, margin = cp_margin, angular_momentum = am_gain,
                                  reach_margin = cp_reach_margin})
  c.wholebody = {c.model, c.sot, c.com, c.chest, c.posture, cp, c.angular_momentum}
  if c.com_viability then c.wholebody[#c.wholebody + 1] = c.com_viability end
  hrp2.rate_groups(c, {wholebody_period = wholebody_period})
  print(string.format("capture-point CoM law: k %.3g 1/s, omega %.4f 1/s, CoP box x [%.4f, %.4f] y [%.4f, %.4f] m",
                      cp_gain, math.sqrt(cp.gravity / cp.com_height), cp.support[1], cp.support[2], cp.support[3],
                      cp.support[4]))
  local h, r = boxes.hull, boxes.reach
  print(string.format("  the soles' hull x [%.4f, %.4f] y [%.4f, %.4f] m%s", h[1], h[2], h[3], h[4],
                      r and string.format("; the stage's CoP reach for m g = %.2f N x [%.4f, %.4f] y [%.4f, %.4f] m (%s)",
                                          model:mass() * 9.81, r[1], r[2], r[3], r[4], boxes.reach_margin > 0 and
                                            string.format("the law's box kept %g m inside it", boxes.reach_margin) or
                                            "cp_reach_margin=0: not applied") or ""))
end
local contacts = contact_check and dofile("scripts/wholebody/push_contact.lua").watch(robot, out) or nil
local stage, vsa, compliance, t_switch = c.stage, c.vsa, c.compliance, c.t_switch
print(string.format("settled on torque sources: waist z %.5f m", robot.q(now())[3]))

local csv, png = out .. "/balance.csv", out .. "/balance.png"
local traced = {name = "trace_balance", file = csv, decimation = 10, robot.com, com.error, sot.tau, vsa.tau,
                vsa.stiffness, robot.foot_wrenches, robot.wrench}
if compliance then traced[#traced + 1] = compliance.K end
if constrained then
  traced[#traced + 1] = sot.f
  traced[#traced + 1] = sot.status
  traced[#traced + 1] = sot.active_set_changes
  traced[#traced + 1] = sot.torque_rate_binding
  traced[#traced + 1] = sot.chest_residual  -- the chest's level, or the angular momentum's in its place
end
-- tight_limit: the joint's limits at tight_rad either side of where it stands now (what
-- JointLimitBounds is given with joint_limits), checked on the simulator's joint angles.
local tight_index, tight_q0
if tight_joint then
  tight_index = hrp2.joint_index(tight_joint)
  tight_q0 = robot.joint_q(now())[tight_index]
  traced[#traced + 1] = robot.joint_q
end
if rate_torque_limits then
  traced[#traced + 1] = vsa.torque_lower  -- the bounds as the actuators give them (the stage
  traced[#traced + 1] = vsa.torque_upper  -- reads them at its tick, through its group's boundary)
  traced[#traced + 1] = sot.torque_bounds_dropped
end
if cp then
  traced[#traced + 1] = cp.capture_point
  traced[#traced + 1] = cp.cop
end
if c.com_viability then  -- the bounds, whether the state is viable, how far the stage missed them
  for _, s in ipairs{"lower", "upper", "viable"} do traced[#traced + 1] = c.com_viability[s] end
  traced[#traced + 1] = sot.com_viability_residual
end
local tracer = trace(traced)
-- The push as phases switched inside the tick (scripts/sequence.lua), in one run: the
-- wrench on the waist from push_at s after the switch, for 0.1 s.
-- posture_step: with the push, the posture task's reference of one joint moves by step_rad.
local push_entry = {{robot, "wrench", {0, force, 0, 0, 0, 0}}}
if step_joint then
  local q_ref = {table.unpack(c.q_ref)}
  q_ref[hrp2.joint_index(step_joint)] = q_ref[hrp2.joint_index(step_joint)] + step_rad
  push_entry[#push_entry + 1] = {c.posture, "p_ref", q_ref}
end
local sequence = dofile("scripts/sequence.lua")
local seq = sequence.new("phases", {
  {"stand", after = push_at},
  {"push", entry = push_entry, after = 0.1},
  {"recover", entry = {{robot, "wrench", {0, 0, 0, 0, 0, 0}}}},
})
local com0 = robot.com(now())
local stats = {run{seconds = seconds}}
tracer:close()
if contacts then contacts.tracer:close() end
-- The CoM at the push's end (the recovery's first tick), from the trace.
local recover_tick = sequence.entered(seq).recover
local com_pushed, tight_travel
-- torque_steps: the whole-body reference's largest change from one 1 ms row to the next
-- (the stage's period), over the run after the switch and over the push and the 0.2 s after
-- it; and how many rows the constrained stage reported infeasible (status 1)
local push_tick = sequence.entered(seq).push
local steps = {all = 0, all_joint = 0, push = 0, push_joint = 0, infeasible = 0, dropped = 0,
               changed = 0, unchanged = 0, changed_rows = 0, rate_rows = 0, big = {}}
-- contact_check: the CoM's horizontal distance from where it stood, from the push's onset:
-- its RMS, and the last row it was more than settle_band away (the settling time)
local settle_band = 1e-3
local away = {sum_sq = 0, rows = 0, last_out = nil, last_row = nil}
do
  local f = assert(io.open(csv))
  local col, i = {}, 0
  for name in f:read("l"):gmatch("[^,]+") do
    i = i + 1
    col[name] = i
  end
  local previous, previous_changes
  for line in f:lines() do
    local r = {}
    for x in line:gmatch("[^,]+") do r[#r + 1] = tonumber(x) end
    if torque_steps and r[col["tick"]] > t_switch then
      local tau = {}
      for a = 1, n do tau[a] = r[col[string.format("sot.tau[%d]", a - 1)]] end
      -- whether the solver's active set changed since the last row (1 ms: one solve at 1 kHz)
      local changes = col["sot.active_set_changes"] and r[col["sot.active_set_changes"]]
      local changed = changes and previous_changes and changes > previous_changes
      if previous then
        local in_push = r[col["tick"]] > push_tick and r[col["tick"]] <= push_tick + math.floor(0.3 / dt() + 0.5)
        local row_max, row_joint = 0, 0
        for a = 1, n do
          local d = math.abs(tau[a] - previous[a])
          if d > steps.all then steps.all, steps.all_joint = d, a end
          if in_push and d > steps.push then steps.push, steps.push_joint = d, a end
          if d > row_max then row_max, row_joint = d, a end
        end
        if changed then
          steps.changed_rows = steps.changed_rows + 1
          steps.changed = math.max(steps.changed, row_max)
        else
          steps.unchanged = math.max(steps.unchanged, row_max)
        end
        if row_max > 3.0 then
          steps.big[#steps.big + 1] = {t = r[col["tick"]] * dt(), d = row_max, joint = row_joint, changed = changed}
        end
      end
      if col["sot.torque_rate_binding"] and r[col["sot.torque_rate_binding"]] > 0 then steps.rate_rows = steps.rate_rows + 1 end
      previous, previous_changes = tau, changes
      if col["sot.status"] and r[col["sot.status"]] == 1 then steps.infeasible = steps.infeasible + 1 end
      if col["sot.torque_bounds_dropped"] and r[col["sot.torque_bounds_dropped"]] == 1 then
        steps.dropped = steps.dropped + 1
      end
    end
    if contact_check and r[col["tick"]] >= push_tick then
      local dx, dy = r[col["robot.com[0]"]] - com0[1], r[col["robot.com[1]"]] - com0[2]
      local d2 = dx * dx + dy * dy
      away.sum_sq, away.rows = away.sum_sq + d2, away.rows + 1
      if d2 > settle_band * settle_band then away.last_out = r[col["tick"]] end
      away.last_row = r[col["tick"]]
    end
    if r[col["tick"]] == recover_tick then com_pushed = {r[col["robot.com[0]"]], r[col["robot.com[1]"]], r[col["robot.com[2]"]]} end
    if tight_index then
      local travel = r[col[string.format("robot.joint_q[%d]", tight_index - 1)]] - tight_q0
      tight_travel = math.max(tight_travel or 0, math.abs(travel))
    end
  end
  f:close()
end
assert(com_pushed, "the trace has no row at the push's end (tick " .. tostring(recover_tick) .. ")")

-- What happened: the CoM's excursion and return, the stance, the torque tracking.
local t0, t1 = t_switch * dt(), now() * dt()
local rms, worst, worst_rms, iterations, faults = hrp2.tracking(stage, t0, t1)
local com1 = robot.com(now())
local w = robot.foot_wrenches(now())
local compute = 0
for _, s in ipairs(stats) do compute = compute + s.compute_mean_us / #stats end
print(string.format("push %.0f N for 0.1 s at %.2f s: the CoM %.4f m aside at its end; after %.2f s: CoM at " ..
                    "(%.4f, %.4f, %.4f) m from where it started; feet carry %.1f N", force, push_at,
                    com_pushed[2] - com0[2], seconds, com1[1] - com0[1], com1[2] - com0[2], com1[3] - com0[3],
                    w[3] + w[9]))
print(string.format("torque tracking: RMS %.4f N m over all joints; worst %s RMS %.4f N m; MPC iterations %.2f per " ..
                    "tick, faults %d; %.0f us per tick", rms, joints[worst], worst_rms, iterations,
                    faults, compute))

if compliance then
  local K, Kd = compliance.K(now()), vsa.stiffness(now())
  local worst_k = 0
  for a = 1, n do worst_k = math.max(worst_k, math.abs(Kd[a] - K[a]) / K[a]) end
  print(string.format("inverse compliance: K* r_hip_pitch %.0f, r_knee %.0f, r_ankle_pitch %.0f N m/rad; the springs " ..
                      "within %.1f %% of K* (worst joint); fault %s", K[3], K[4], K[5], 100 * worst_k,
                      tostring(compliance.fault(now()))))
end
-- The figures, for the regression runs and docs/results.md.
local record = metrics.new(out, "balance")
record:result("com_push_mm", 1e3 * (com_pushed[2] - com0[2]), "mm", "CoM displacement along the push at its end")
for i, axis in ipairs{"x", "y", "z"} do
  record:result("com_end_" .. axis .. "_mm", 1e3 * (com1[i] - com0[i]), "mm", "CoM offset at the end of the run")
end
record:result("feet_force", w[3] + w[9], "N", "vertical force on the feet at the end")
record:result("torque_rms", rms, "N m", "joint torque tracking: RMS over the joints")
record:result("torque_worst_joint", worst, "", "the joint that tracks worst (1-based, hrp2.joints)")
record:result("torque_worst_rms", worst_rms, "N m", "its RMS")
record:result("mpc_iterations", iterations, "", "MPC iterations per joint and tick")
record:result("mpc_faults", faults, "", "MPC faults")
record:timing("tick_us", compute, "us", "compute per 10 kHz tick")
if compliance then
  local K, Kd = compliance.K(now()), vsa.stiffness(now())
  local worst_k = 0
  for a = 1, n do worst_k = math.max(worst_k, math.abs(Kd[a] - K[a]) / K[a]) end
  record:result("K_ref_r_hip_pitch", K[3], "N m/rad", "K* at the end")
  record:result("K_ref_r_knee", K[4], "N m/rad", "K* at the end")
  record:result("K_ref_r_ankle_pitch", K[5], "N m/rad", "K* at the end")
  record:result("K_worst_error_pct", 100 * worst_k, "%", "springs against K* at the end, worst joint")
  record:result("compliance_fault", compliance.fault(now()), "", "the compliance stage's fault flag")
end
if tight_index then
  record:result("tight_limit_travel_mrad", 1e3 * tight_travel, "mrad",
                "largest excursion of " .. tight_joint .. " from where it stood (1 kHz trace)")
  record:result("tight_limit_margin_mrad", 1e3 * (tight_rad - tight_travel), "mrad",
                "its closest approach to the limits at tight_rad (negative: crossed)")
  print(string.format("%s: moved up to %.2f mrad from where it stood, its limits at %.2f mrad (%s)", tight_joint,
                      1e3 * tight_travel, 1e3 * tight_rad, joint_limits and "bounded" or "not bounded"))
end
if torque_steps then
  record:result("torque_step_max", steps.all, "N m", "the whole-body torque's largest 1 ms change after the switch")
  record:result("torque_step_joint", steps.all_joint, "", "its joint (1-based, hrp2.joints)")
  record:result("torque_step_push", steps.push, "N m", "the same over the push and the 0.2 s after it")
  record:result("torque_step_push_joint", steps.push_joint, "", "its joint")
  record:result("sot_infeasible_ms", steps.infeasible, "", "1 ms rows where the constrained stage was infeasible")
  if constrained then
    record:result("torque_step_active_set", steps.changed, "N m", "the largest 1 ms change at a row whose active set changed")
    record:result("torque_step_same_set", steps.unchanged, "N m", "the largest 1 ms change at a row whose active set did not")
    record:result("active_set_change_ms", steps.changed_rows, "", "1 ms rows where the solver's active set changed")
    record:result("torque_rate_binding_ms", steps.rate_rows, "", "1 ms rows where the torque-rate level bound a joint")
    print(string.format("active set changed in %d rows: largest step there %.3f N m, elsewhere %.3f N m; the torque " ..
                        "rate bound in %d rows; steps > 3 N m: %d", steps.changed_rows, steps.changed, steps.unchanged,
                        steps.rate_rows, #steps.big))
    table.sort(steps.big, function(a, b) return a.d > b.d end)
    for k = 1, math.min(8, #steps.big) do
      local b = steps.big[k]
      print(string.format("  step %.3f N m %s at %.4f s (%s)", b.d, joints[b.joint], b.t,
                          b.changed and "active set changed" or "same active set"))
    end
  end
  if rate_yield then
    record:result("torque_bounds_dropped_ms", steps.dropped, "", "1 ms rows solved again without the rate bounds")
  end
  print(string.format("whole-body torque steps (1 ms): largest %.3f N m (%s), in the push %.3f N m (%s); " ..
                      "infeasible solves in %d rows, rate bounds dropped in %d", steps.all, joints[steps.all_joint] or "-", steps.push,
                      joints[steps.push_joint] or "-", steps.infeasible, steps.dropped))
end
if contacts then
  -- the CoM from the push on: how far, and when it came back for good
  -- (the rows are 10 ticks apart: it came back at the row after the last one away)
  local settle_ms = away.last_out and 1e3 * (away.last_out + 10 - recover_tick) * dt() or 0
  if away.last_out and away.last_out == away.last_row then settle_ms = -1 end
  record:result("com_rms_mm", 1e3 * math.sqrt(away.sum_sq / math.max(1, away.rows)), "mm",
                "RMS of the CoM's horizontal distance from where it stood, from the push's onset (1 ms rows)")
  record:result("settle_ms", settle_ms, "ms",
                "from the push's end until the CoM stays within 1 mm (horizontal) of where it stood; -1: not in the run")
  print(string.format("CoM from the push on: RMS %.3f mm from where it stood; %s", 1e3 * math.sqrt(away.sum_sq /
                      math.max(1, away.rows)), settle_ms >= 0 and string.format("within 1 mm for good %.0f ms after the push",
                      settle_ms) or "not back within 1 mm at the end"))
  -- the feet over the push and after it, from the simulator's contact data
  local verdict = contacts.judge(sequence.entered(seq).push, robot)
  for _, f in ipairs(verdict.figures) do record:result(f[1], f[2], f[3], f[4]) end
  print(verdict.summary)
end
record:write()

local stiffness_plot = compliance and "compliance.K[2],vsa.stiffness[2],compliance.K[3],vsa.stiffness[3]=K* and K [N m/rad]"
                       or "vsa.stiffness[2],vsa.stiffness[3]=stiffness [N m/rad]"
local plotted = os_util.plot(csv, png, string.format("Two-stage control: a %.0f N push on 30 VSAs", force),
             {"robot.com[1]=CoM y [m]", "robot.wrench[1]=push [N]", "sot.tau[3],vsa.tau[3]=r_knee torque [N m]",
              "sot.tau[2],vsa.tau[2]=r_hip_pitch torque [N m]", stiffness_plot})
print("wrote " .. csv .. (plotted and (" and " .. png) or " (no plot)"))

assert(not robot.diverged(now()), "the simulation diverged")
assert(math.abs(com1[3] - com0[3]) < 0.01, string.format("the CoM dropped %.4f m: the robot did not stand", com0[3] - com1[3]))
assert(faults == 0, faults .. " MPC faults")
-- The bounds hold the joint at its limit, but through the joint stage (a torque reaches
-- the link 5-10 ms late through its spring) it can pass it a little: 1 mrad allowed.
if tight_index and joint_limits then
  assert(tight_travel <= tight_rad + 1e-3, string.format("%s passed its limit by %.2f mrad with the bounds on",
                                                         tight_joint, 1e3 * (tight_travel - tight_rad)))
end
-- The push moved the robot (a 4 N s impulse on 58 kg is 7 cm/s: millimetres in 0.1 s),
-- and the CoM task brought it back: kp = 100, kd = 20 is critically damped at 10 rad/s,
-- which alone leaves under 2 % of the excursion 0.6 s later; the bound, 25 %, leaves room
-- for the posture task (lower priority, the same gains in what is left free) and the
-- actuators' lag.
-- The capture-point law (the default stage) is not that PD: inside its box the capture
-- point's error decays at k (xi' = -k (xi - xi_ref)) and the CoM follows it at omega
-- (c' = omega (xi - c)), so from rest d away the CoM is d (k e^{-omega t} - omega e^{-k t}) /
-- (k - omega) away t later: 19 % of d 0.6 s after the push (omega 3.47 1/s, k 10 1/s), where
-- the PD leaves 2 %; 0.1 % 2.1 s after it (the push sweep's runs). That share is added to
-- the same 25 %.
local function law_share(t)
  if not cp then return 0 end
  local w, k = math.sqrt(cp.gravity / cp.com_height), cp_gain
  if math.abs(k - w) < 1e-9 * w then return (1 + w * t) * math.exp(-w * t) end
  return (k * math.exp(-w * t) - w * math.exp(-k * t)) / (k - w)
end
if force ~= 0 and seconds - push_at - 0.1 >= 0.5 then
  -- (a sweep's small pushes move it less: push_sweep.lua asks only that it come back)
  assert(contact_check or math.abs(com_pushed[2] - com0[2]) > 1e-3, "the push did not move the CoM")
  local share = 0.25 + law_share(seconds - push_at - 0.1)
  for i = 1, 3 do
    assert(math.abs(com1[i] - com0[i]) < share * math.abs(com_pushed[2] - com0[2]),
           string.format("the CoM did not return (axis %d: %.4f m, more than %.0f %% of the %.4f m the push moved it)",
                         i, com1[i] - com0[i], 100 * share, com_pushed[2] - com0[2]))
  end
end
