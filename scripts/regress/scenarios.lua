-- The scenarios of the regression runs (scripts/regress/run.lua): every experiment of
-- the paper and of the project, each run as its own process and compared with its golden
-- in tests/regress/golden/<name>/.
--
-- Per scenario:
--   command    the script and its arguments after sotvsa; "$out" is the run's directory
--   metrics    the figures file the script writes there (scripts/metrics.lua)
--   trace      the traced signals compared as tubes: the tracer's file, the golden's grid
--              (`every` ticks: a multiple of the file's row spacing), the time warp allowed
--              (`warp` ticks: a shift of an event by that much still passes; at least the
--              file's row spacing to have an effect), the columns
--   metric_tolerances, signal_tolerances
--              {default = {abs =, rel =}, {pattern, abs =, rel =}, ...}: the first pattern
--              (a Lua pattern on the whole name) that matches decides
--   fast       part of the subset CI runs (every scenario is, today: the set runs in a
--              few minutes on two cores)
--   layout     the graph's execution layout, recorded in the provenance
--
-- Tolerances. A run on the same binary, inputs and SIMD dispatch repeats its trace to
-- the bit (ctest regress.runs_are_deterministic). Across machines the lockstep MPC kernel
-- (AVX2 + FMA, or scalar MPCs without AVX2), glibc's libm variants and -march=native
-- change the rounding: measured, every figure moved by at most 3e-9 of its value and
-- every trace by less than the golden's 10-digit rounding (docs/regression.md). So the
-- tolerances are not set by machine noise: 1e-3 of a figure or of a signal's scale (a
-- change of 0.1 % fails, a million times the noise), and for what is discrete (iteration
-- counts, a rise crossing 97 % on a tick, event times on the 10 kHz or the 1 ms grid) an
-- absolute allowance of about one step.
local single_actuator_signals = function(joints)
  local s = {"ref.out[0]"}
  for _, j in ipairs(joints) do
    s[#s + 1] = j .. "_sim.tau[0]"
    s[#s + 1] = j .. "_sim.K[0]"
  end
  return s
end

-- Figures of a single-actuator run: torque errors relative to their size; the iteration
-- counts, the worst pulse's rise and A.3's recovery (0.1 ms ticks) are discrete.
local vsa_metric_tolerances = {
  default = {abs = 1e-9, rel = 1e-3},
  {"[%w_]+%.iterations_max", abs = 1, rel = 0},
  {"[%w_]+%.iterations_mean", abs = 0.005, rel = 0},
  {"[%w_]+%.rise_97_worst_ms", abs = 0.1, rel = 0},
  {"[%w_]+%.recovery_ms", abs = 0.1, rel = 0},
  {"[%w_]+%.overshoot_max_pct", abs = 0.01, rel = 1e-3},
  {"[%w_]+%.faults", abs = 0, rel = 0},
}
local vsa_signal_tolerances = {default = {abs = 1e-9, rel = 1e-3}}

local function single_actuator(s)
  return {
    name = s.name, fast = true,
    command = {"scripts/vsa/single_actuator.lua", "$out", s.run},
    metrics = "vsa_" .. s.run .. ".metrics.csv",
    trace = {file = "vsa_" .. s.run .. ".csv", every = 10, warp = 1, signals = single_actuator_signals(s.joints)},
    metric_tolerances = vsa_metric_tolerances,
    signal_tolerances = vsa_signal_tolerances,
    layout = "one thread at the base rate (10 kHz)",
  }
end

-- The humanoid: positions and forces relative to their size; the CoM's millimetre
-- figures also absolutely (the offsets at the end are differences of near-equal
-- positions, 1e-4 mm: 2 micrometres is what matters).
local wholebody_metric_tolerances = {
  default = {abs = 1e-9, rel = 1e-3},
  {"com_.*_mm", abs = 2e-3, rel = 1e-3},
  {"torque_worst_joint", abs = 0, rel = 0},
  {"mpc_faults", abs = 0, rel = 0},
  {"sot_faults", abs = 0, rel = 0},
  {"compliance_fault", abs = 0, rel = 0},
  {"ends_standing", abs = 0, rel = 0},
  {"mpc_iterations", abs = 0.005, rel = 0},
}
local wholebody_signal_tolerances = {default = {abs = 1e-9, rel = 1e-3}}
local balance_signals = {"robot.com[1]", "robot.com[2]", "sot.tau[2]", "sot.tau[3]", "vsa.tau[2]", "vsa.tau[3]",
                         "vsa.tau[22]", "vsa.stiffness[2]", "vsa.stiffness[3]", "robot.foot_wrenches[2]",
                         "robot.foot_wrenches[8]"}
-- hrp2.rate_groups: the groups tick inline in a fast run (the same values as on threads)
local groups_layout = "rate groups: base every tick (joint stage, simulator); wholebody every 10 ticks, " ..
                      "latency 10; compliance every 50, latency 50 (hrp2.rate_groups; inline when fast)"

local function balance(s)
  local command = {"scripts/wholebody/balance.lua", "$out", s.seconds or "1.0", s.force or "40"}
  for _, a in ipairs(s.args) do command[#command + 1] = a end
  local signals = {table.unpack(balance_signals)}
  for _, extra in ipairs(s.extra_signals or {}) do signals[#signals + 1] = extra end
  return {
    name = s.name, fast = true, command = command, metrics = "balance.metrics.csv",
    trace = {file = "balance.csv", every = 100, warp = 10, signals = signals},
    metric_tolerances = wholebody_metric_tolerances,
    signal_tolerances = wholebody_signal_tolerances,
    layout = groups_layout,
  }
end

-- The jump: take-off and touchdown are read on the 10 kHz force trace (two ticks
-- allowed), the phases switch at exact ticks (a Sequencer; the landing one tick after the
-- touchdown: two ticks allowed, as for it), the impact's delay is searched in 1 ms steps
-- (one step allowed); the landing's 10 kHz force peak is one sample of an impact on the
-- stiff ground (2 %); the end's offset and speed are near zero (absolute). The traces get
-- a 2 ms warp: an event a few ticks later still passes.
local jump_metric_tolerances = {
  default = {abs = 1e-9, rel = 1e-3},
  {"t_lift", abs = 2e-4, rel = 0}, {"t_land", abs = 2e-4, rel = 0}, {"flight_time", abs = 2e-4, rel = 0},
  {"phase_.*", abs = 2e-4, rel = 0},
  {"impact_delay_.*", abs = 1e-3, rel = 0},
  {"peak_landing_force", abs = 0, rel = 0.02},
  {"end_offset", abs = 1e-5, rel = 0},
  {"end_speed", abs = 1e-5, rel = 0},
  {"torque_worst_joint", abs = 0, rel = 0},
  {"mpc_faults", abs = 0, rel = 0}, {"sot_faults", abs = 0, rel = 0},
  {"compliance_fault", abs = 0, rel = 0}, {"ends_standing", abs = 0, rel = 0}, {"cone_held", abs = 0, rel = 0},
  {"takeoff_.*_joint", abs = 0, rel = 0},
  {"mpc_iterations", abs = 0.005, rel = 0},
}
local jump_signal_tolerances = {default = {abs = 1e-9, rel = 1e-3}}
local function jump(s)
  local command = {"scripts/wholebody/jump.lua", "$out"}
  for _, a in ipairs(s.args) do command[#command + 1] = a end
  local with_vsa = s.vsa
  local tau = with_vsa and "vsa.tau" or "robot.tau"
  local signals = {"robot.com[2]", "robot.com_velocity[2]", "robot.foot_wrenches[2]", "robot.foot_wrenches[8]",
                   "sot.tau[2]", tau .. "[2]", "sot.tau[3]", tau .. "[3]", "robot.joint_q[3]"}
  if with_vsa then signals[#signals + 1] = "vsa.stiffness[3]" end
  return {
    name = s.name, fast = true, command = command, metrics = "jump.metrics.csv",
    trace = {file = "jump.csv", every = 100, warp = 20, signals = signals},
    metric_tolerances = jump_metric_tolerances,
    signal_tolerances = jump_signal_tolerances,
    layout = s.layout or groups_layout,
  }
end

-- One line per scenario, its name a literal (tests/regress/CMakeLists.txt reads the
-- names from here to make a ctest of each).
return {
  {name = "demo_filter", fast = true, command = {"scripts/demo_filter.lua", "$out"}, metrics = "demo_filter.metrics.csv",
   trace = {file = "demo_filter.csv", every = 10, warp = 0, signals = {"ref.out[0]", "filter.x[0]"}},
   metric_tolerances = {default = {abs = 1e-12, rel = 1e-12}},
   signal_tolerances = {default = {abs = 1e-9, rel = 1e-9}},
   layout = "one thread at the base rate (10 kHz)"},
  single_actuator{name = "vsa_A1", run = "A1", joints = {"awas", "maccepa"}},
  single_actuator{name = "vsa_A2", run = "A2", joints = {"awas", "maccepa"}},
  single_actuator{name = "vsa_A3", run = "A3", joints = {"awas", "awas_noobs", "maccepa", "maccepa_noobs", "awas_link"}},
  single_actuator{name = "vsa_Fig8", run = "Fig8", joints = {"awas_free", "awas_const", "maccepa_free", "maccepa_const"}},
  -- The paper's two stages (its equality-only stack of tasks, balance.lua's default before
  -- session 16) under the 40 N push: kept on stage=equality (docs/hqp.md 6.16: the default
  -- holds a 40 N push too, with a CoM that returns at omega, not at the PD's 10 rad/s).
  balance{name = "balance", args = {"stage=equality"}},
  balance{name = "balance_compliance", args = {"stage=equality", "compliance"},
          extra_signals = {"compliance.K[2]", "compliance.K[3]"}},
  balance{name = "balance_first_order", args = {"stage=equality", "first_order"}},
  -- balance.lua's default stage (stage=best, docs/hqp.md 6.16) under the issue's 80 N push,
  -- which the equality-only stage tips under: the simulator's contact figures (contact_check)
  -- and the torque steps are figures of the golden too.
  balance{name = "balance_default", seconds = "1.5", force = "80", args = {"contact_check", "torque_steps"},
          extra_signals = {"cp.capture_point[1]", "cp.cop[1]"}},
  -- The constrained stage with the capture-point law (docs/hqp.md 6.8-6.9): a 150 N push,
  -- below the 204 N the push sweep finds it holds with the law's box inside the stage's
  -- CoP reach (6.19; 119 N with the box on the reach's edge), three times what the others hold.
  balance{name = "balance_capture_point", seconds = "1.5", force = "150",
          args = {"constrained", "min_normal_force=80", "sole_margin=0.02", "sole_margin_x=0.1", "capture_point",
                  "cp_margin=0.037", "angular_momentum=3"}},
  -- Joint-limit bounds (docs/hqp.md 6.10): the posture asks r_shoulder_roll 0.3 rad down,
  -- its limits are tightened to 0.05 rad either side of where it stands.
  balance{name = "balance_joint_limits", force = "0",
          args = {"constrained", "joint_limits", "tight_limit=r_shoulder_roll:0.05", "posture_step=r_shoulder_roll:-0.3"},
          extra_signals = {"robot.joint_q[17]"}},
  -- Torque bounds from the actuators' rates (docs/hqp.md 6.12): the 80 N push on the
  -- constrained stage, each joint's torque within what its VSA reaches in 2 ms.
  balance{name = "balance_rate_limits", seconds = "1.5", force = "80", args = {"constrained", "rate_torque_limits"},
          extra_signals = {"vsa.torque_lower[2]", "vsa.torque_upper[2]", "vsa.torque_lower[3]", "vsa.torque_upper[3]"}},
  jump{name = "jump_ideal", args = {}, vsa = false},
  jump{name = "jump_vsa", args = {"actuators=vsa"}, vsa = true},
  jump{name = "jump_vsa_compliance", args = {"actuators=vsa", "compliance"}, vsa = true},
  jump{name = "jump_vsa_first_order", args = {"actuators=vsa", "hold=first_order"}, vsa = true},
  jump{name = "jump_vsa_compliance_200hz", args = {"actuators=vsa", "compliance", "wholebody_hz=200"}, vsa = true,
       layout = groups_layout:gsub("wholebody every 10 ticks, latency 10", "wholebody every 50 ticks, latency 50")},
}
