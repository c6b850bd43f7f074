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
-- differs: AVX2 with fused multiply-adds, or on a CPU without AVX2 the scalar MPCs (what
-- SOTVSA_SIMD=baseline forces). The tolerances below are sized from that measured
-- difference (docs/regression.md): a few times the largest difference seen, so that a
-- change of a few per cent in a figure or a trace fails.
local single_actuator_signals = function(joints)
  local s = {"ref.out[0]"}
  for _, j in ipairs(joints) do
    s[#s + 1] = j .. "_sim.tau[0]"
    s[#s + 1] = j .. "_sim.K[0]"
  end
  return s
end

-- Figures of a single-actuator run: torque errors are compared relative to their size;
-- counts of iterations and the worst pulse's rise are discrete (one more DDP iteration on
-- one tick, the rise crossing 97 % one tick later), so they get an absolute allowance.
local vsa_metric_tolerances = {
  default = {abs = 1e-6, rel = 0.01},
  {"[%w_]+%.iterations_max", abs = 3, rel = 0},
  {"[%w_]+%.iterations_mean", abs = 0.02, rel = 0},
  {"[%w_]+%.rise_97_worst_ms", abs = 0.25, rel = 0},
  {"[%w_]+%.overshoot_max_pct", abs = 0.2, rel = 0.02},
  {"[%w_]+%.faults", abs = 0, rel = 0},
}
local vsa_signal_tolerances = {default = {abs = 1e-6, rel = 0.01}}

local function single_actuator(s)
  return {
    name = s.name, fast = true,
    command = {"scripts/vsa/single_actuator.lua", "$out", s.run},
    metrics = "vsa_" .. s.run .. ".metrics.csv",
    trace = {file = "vsa_" .. s.run .. ".csv", every = 5, warp = 1, signals = single_actuator_signals(s.joints)},
    metric_tolerances = vsa_metric_tolerances,
    signal_tolerances = vsa_signal_tolerances,
    layout = "one thread at the base rate (10 kHz)",
  }
end

-- The humanoid: positions and forces relative to their size; the CoM's millimetre
-- figures absolutely (they are differences of near-equal positions).
local wholebody_metric_tolerances = {
  default = {abs = 1e-6, rel = 0.02},
  {"com_.*_mm", abs = 0.05, rel = 0.05},
  {"torque_worst_joint", abs = 0, rel = 0},
  {"mpc_faults", abs = 0, rel = 0},
  {"sot_faults", abs = 0, rel = 0},
  {"compliance_fault", abs = 0, rel = 0},
  {"ends_standing", abs = 0, rel = 0},
  {"mpc_iterations", abs = 0.02, rel = 0},
}
local wholebody_signal_tolerances = {default = {abs = 1e-6, rel = 0.02}}
local balance_signals = {"robot.com[1]", "robot.com[2]", "sot.tau[2]", "sot.tau[3]", "vsa.tau[2]", "vsa.tau[3]",
                         "vsa.tau[22]", "vsa.stiffness[2]", "vsa.stiffness[3]", "robot.foot_wrenches[2]",
                         "robot.foot_wrenches[8]"}
local wholebody_layout = "one thread at the base rate (10 kHz); sot every 10 ticks (1 kHz), compliance every 50 (200 Hz)"

local function balance(s)
  local command = {"scripts/wholebody/balance.lua", "$out", "1.0", "40"}
  for _, a in ipairs(s.args) do command[#command + 1] = a end
  local signals = {table.unpack(balance_signals)}
  for _, extra in ipairs(s.extra_signals or {}) do signals[#signals + 1] = extra end
  return {
    name = s.name, fast = true, command = command, metrics = "balance.metrics.csv",
    trace = {file = "balance.csv", every = 50, warp = 10, signals = signals},
    metric_tolerances = wholebody_metric_tolerances,
    signal_tolerances = wholebody_signal_tolerances,
    layout = wholebody_layout,
  }
end

-- The jump: the events (take-off, touchdown) may move by a tick across machines, so the
-- traces get a 2 ms warp and the event times an absolute allowance; the landing's
-- 10 kHz force peak is a single sample of an impact and varies most.
local jump_metric_tolerances = {
  default = {abs = 1e-6, rel = 0.02},
  {"t_lift", abs = 2e-3, rel = 0}, {"t_land", abs = 2e-3, rel = 0}, {"flight_time", abs = 2e-3, rel = 0},
  {"phase_.*", abs = 2e-3, rel = 0},
  {"impact_delay_.*", abs = 2e-3, rel = 0},
  {"peak_landing_force", abs = 0, rel = 0.1},
  {"end_offset", abs = 1e-3, rel = 0},
  {"end_speed", abs = 1e-3, rel = 0},
  {"foot_clearance", abs = 2e-3, rel = 0},
  {"torque_worst_joint", abs = 0, rel = 0},
  {"mpc_faults", abs = 0, rel = 0}, {"sot_faults", abs = 0, rel = 0},
  {"compliance_fault", abs = 0, rel = 0}, {"ends_standing", abs = 0, rel = 0},
  {"mpc_iterations", abs = 0.02, rel = 0},
  {"r_sole_compliance_.*", abs = 0, rel = 0.05},
}
local jump_signal_tolerances = {default = {abs = 1e-6, rel = 0.02}}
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
    trace = {file = "jump.csv", every = 50, warp = 20, signals = signals},
    metric_tolerances = jump_metric_tolerances,
    signal_tolerances = jump_signal_tolerances,
    layout = wholebody_layout,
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
  single_actuator{name = "vsa_A3", run = "A3", joints = {"awas", "awas_noff", "maccepa", "maccepa_noff"}},
  single_actuator{name = "vsa_Fig8", run = "Fig8", joints = {"awas_free", "awas_const", "maccepa_free", "maccepa_const"}},
  balance{name = "balance", args = {}},
  balance{name = "balance_compliance", args = {"compliance"}, extra_signals = {"compliance.K[2]", "compliance.K[3]"}},
  balance{name = "balance_first_order", args = {"first_order"}},
  jump{name = "jump_ideal", args = {}, vsa = false},
  jump{name = "jump_vsa", args = {"actuators=vsa"}, vsa = true},
  jump{name = "jump_vsa_compliance", args = {"actuators=vsa", "compliance"}, vsa = true},
  jump{name = "jump_vsa_first_order", args = {"actuators=vsa", "hold=first_order"}, vsa = true},
}
