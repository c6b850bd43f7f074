-- The balance controller as two processes over LCM, on one machine or two:
--
--   robot    (process A, 10 kHz): the humanoid (WholeBodySimulator) and the joint stage
--            (30 VSAs, their 30 MPCs in a VsaMpcBank); receives joint_references_t
--            (watchdog: 50 ms, then the settling joint PD's torques), publishes
--            robot_state_t (q, v, contacts, foot wrenches) and joint_state_t at 1 kHz
--   controller (process B, 1 kHz): the whole-body stage (RobotDynamics, the CoM, chest
--            and posture tasks, SotTorqueSolver) and, with `compliance`, the compliance
--            stage (200 Hz, a rate group on its own thread); receives robot_state_t,
--            publishes joint_references_t (tau_ref, stiffness_ref) at 1 kHz
--   reference the same balance in one process (hrp2.balance_controller, rate groups: the
--            whole-body result visible 10 ticks after the state it comes from), settled
--            as long as the robot process was, for the comparison
--   compare  the two runs side by side: the loop's latency, the CoM, the torques
--
--   sotvsa scripts/wholebody/two_process.lua robot OUT [seconds] [compliance]
--   sotvsa scripts/wholebody/two_process.lua controller OUT [seconds] [compliance]
--   sotvsa scripts/wholebody/two_process.lua reference OUT [seconds] [compliance]
--   sotvsa scripts/wholebody/two_process.lua compare OUT [check]
-- scripts/wholebody/two_process.sh starts both processes (and the reference, and the
-- comparison) inside a private network namespace.
--
-- The start, so that both processes begin from the state the single-process run begins
-- from (a settled robot is not still: 0.4 mm of CoM drift in 0.1 s):
--   1. robot: settles 1 s on ideal torque sources (hrp2.settle, as fast as possible), then
--      holds on that joint PD, paced, publishing its state, until the controller echoes a
--      state tick (SOTVSA_WB_SOURCE_TICK: the controller is up);
--   2. robot: announces its switch tick T (SOTVSA_ROBOT_SWITCH_TICK), runs to T and stops
--      ticking; its last state sent is that of T - 1;
--   3. controller: once it has the state of T - 1, aims its tasks there (the CoM and the
--      chest where they are) and starts sending references, computed from that state
--      while the robot waits;
--   4. robot: switches to the VSAs at rest at the first references (the SOT's torques at
--      T - 1), and runs `seconds` paced with the 40 N push at 0.3 s for 0.1 s.
-- The reference settles T - 1 - 10000 ticks more on the PD and switches there: what each
-- controller sees is the same; the robot process ran one more PD tick (0.1 ms).
local role = arg and arg[1]
local out = arg and arg[2] or "out/two_process"
local roles = {robot = true, controller = true, reference = true, compare = true}
if not roles[role] then
  error("usage: sotvsa scripts/wholebody/two_process.lua robot|controller|reference|compare OUT [seconds] [compliance]", 0)
end
local seconds, with_compliance, check = 1.0, false, false
for i = 3, (arg and #arg or 0) do
  if arg[i] == "compliance" then with_compliance = true
  elseif arg[i] == "check" then check = true
  elseif tonumber(arg[i]) then seconds = tonumber(arg[i])
  else error("unknown argument '" .. arg[i] .. "' (seconds, compliance, check)", 0) end
end
if seconds < 0.5 then error("seconds must be >= 0.5 (the push is at 0.3 s for 0.1 s), got " .. seconds, 0) end

local os_util = dofile("scripts/os_util.lua")
local metrics = dofile("scripts/metrics.lua")
os_util.mkdir(out)

local channels = {
  state = "SOTVSA_ROBOT_STATE",              -- robot_state_t, robot -> controller, 1 kHz
  joint_state = "SOTVSA_JOINT_STATE",        -- joint_state_t, robot -> (monitoring), 1 kHz
  references = "SOTVSA_JOINT_REFERENCES",    -- joint_references_t, controller -> robot, 1 kHz
  switch = "SOTVSA_ROBOT_SWITCH_TICK",       -- vector_t: the robot's switch tick (-1: not yet)
  source = "SOTVSA_WB_SOURCE_TICK",          -- vector_t: the robot tick of the state in use
  robot_status = "SOTVSA_STATUS_ROBOT",
  controller_status = "SOTVSA_STATUS_CONTROLLER",
}
local push = {at = 0.3, duration = 0.1, force = 40.0}
local k_z = 20000.0
local settle_end = 10000      -- hrp2.settle: 1 s at 10 kHz
local tau_max = 300           -- [N m] a reference beyond it is a broken message
local ms = 10                 -- robot ticks per millisecond

local function cpu_model()
  return (os_util.read_file("/proc/cpuinfo") or ""):match("model name%s*:%s*([^\n]+)") or "?"
end
local function sleep(s) os.execute("sleep " .. s) end
local function concat(a, b)
  local r = {}
  for _, x in ipairs(a) do r[#r + 1] = x end
  for _, x in ipairs(b) do r[#r + 1] = x end
  return r
end
local function filled(n, v)
  local r = {}
  for i = 1, n do r[i] = v end
  return r
end

-- The push as phases inside the tick, from the run's first tick (as balance.lua).
local function push_sequence(robot)
  local sequence = dofile("scripts/sequence.lua")
  return sequence.new("phases", {
    {"stand", after = push.at},
    {"push", entry = {{robot, "wrench", {0, push.force, 0, 0, 0, 0}}}, after = push.duration},
    {"recover", entry = {{robot, "wrench", {0, 0, 0, 0, 0, 0}}}},
  })
end

local function write_switch(file, t)
  local f = assert(io.open(file, "w"))
  f:write(string.format("%d\n", t))
  f:close()
end

---------------------------------------------------------------------------------------
if role == "robot" then
  dt(1e-4)
  local hrp2 = dofile("scripts/wholebody/hrp2.lua")
  hrp2.load_plugins()
  local lcm = dofile("scripts/lcm/lcm.lua")
  local n = #hrp2.joints
  local robot, _, _, settle_pd = hrp2.settle{"r_sole", "l_sole", "chest", "waist"}
  assert(now() == settle_end, "hrp2.settle no longer ends at tick " .. settle_end)
  local k_min, k_max = hrp2.stiffness_range()
  local refs = lcm.subscribe(channels.references, {type = "joint_references", name = "references", joints = n,
                                                   timeout = 50 * ms, lower = concat(filled(n, -tau_max), k_min),
                                                   upper = concat(filled(n, tau_max), k_max)})
  local source = lcm.subscribe(channels.source, {name = "controller_source", size = 1, timeout = 1000 * ms,
                                                 safe = {-1}, lower = {-1}, upper = {1e15}})
  local switch = new("Constant", "switch_tick", {value = {-1}})
  local opts = {divisor = ms}
  local pub = lcm.publish_robot_state(robot.q, robot.v, robot.contacts, robot.foot_wrenches, channels.state, opts)
  lcm.publish(switch.out, channels.switch, opts)
  lcm.status(channels.robot_status, opts)
  refs:subscribe()
  sink(source.out)

  -- 1. Hold on the PD until the controller echoes a state.
  local waited = 0
  while source.out(now() - 1)[1] < 0 do
    run{seconds = 0.01, realtime = true}
    waited = waited + 0.01
    if waited > 60 then error("robot: no controller echoed a state in 60 s (is it running on the same LCM URL?)", 0) end
  end
  -- 2. The switch tick T (T - 1 a multiple of the state's divisor: its last state sent).
  local T = now() + 2 * ms
  T = T - (T - 1) % ms
  switch.value = {T}
  run{ticks = T - now(), realtime = true}
  -- 3. Wait (not ticking) for the first references. They come once the controller has the
  -- state of T - 1: if that one message was lost, announce T + 10 and send the state of
  -- T + 9 (at most 5 times).
  waited = 0
  local retries = 0
  while refs:accepted() == 0 do
    sleep(0.002)
    waited = waited + 0.002
    if waited > 2 and retries < 5 then
      T, waited, retries = T + ms, 0, retries + 1
      switch.value = {T}
      run{ticks = ms, realtime = true}
      print(string.format("robot: no references yet, switching at %d instead", T))
    elseif waited > 30 then
      error("robot: no references in 30 s after the switch tick " .. T, 0)
    end
  end
  assert(now() == T)
  write_switch(out .. "/switch_tick", T)
  sleep(0.02)  -- the newest of them: all computed from the state of T - 1
  local tau0, K0 = refs.tau_ref(now()), refs.stiffness_ref(now())
  -- 4. The joint stage on the references. The watchdog (50 ms without one): the torques
  -- come from the settling joint PD, which holds half-sitting on the robot's own state,
  -- until references come again; the stiffnesses are the first ones (its safe values).
  refs.safe = concat(tau0, K0)
  local tau_ref = new("Select", "tau_or_pd")
  plug(refs.tau_ref, tau_ref.a)
  plug(settle_pd.out, tau_ref.b)
  plug(refs.timed_out, tau_ref.use_b)
  local stage = hrp2.joint_stage(robot, tau_ref.out, seconds, {metrics_window = seconds})
  if with_compliance then plug(refs.stiffness_ref, stage.bank.K_ref) end
  sink(refs.timed_out)
  lcm.publish_joint_state(robot.joint_q, robot.joint_v, stage.vsa.tau, stage.vsa.stiffness, channels.joint_state, opts)
  local traced = {name = "trace_robot", file = out .. "/robot.csv", robot.com, stage.vsa.tau, refs.tau_ref,
                  refs.source_tick, refs.timed_out, refs.age}
  local tracer = trace(traced)
  push_sequence(robot)
  local t0 = now()
  local stats = run{seconds = seconds, realtime = true}
  tracer:close()
  local rms, _, _, iterations, faults = hrp2.tracking(stage, t0 * dt(), now() * dt())
  print(string.format("robot: switched at tick %d (held %.2f s on the PD for the controller); %s", T,
                      (T - settle_end) * dt(), stats.summary))
  print(string.format("robot: references accepted %d, rejected %d; states sent %d, dropped %d; torque tracking RMS " ..
                      "%.4f N m, MPC iterations %.2f, faults %d", refs:accepted(), refs.rejected(now() - 1), pub:sent(),
                      pub:dropped(), rms, iterations, faults))
  if refs:last_rejection() ~= "" then print("robot: last rejected reference: " .. refs:last_rejection()) end
  local m = metrics.new(out, "robot")
  m:result("switch_tick", T, "", "the tick the VSAs took over")
  m:result("seconds", seconds, "s", "the run after the switch")
  m:result("torque_rms", rms, "N m", "joint torque tracking over the run")
  m:result("mpc_faults", faults, "", "MPC faults")
  m:result("diverged", robot.diverged(now()), "", "the simulation diverged")
  m:timing("references_accepted", refs:accepted(), "", "references accepted")
  m:timing("references_rejected", refs.rejected(now() - 1), "", "references rejected")
  m:run_timing(stats, "10 kHz")
  m:write()
  assert(not robot.diverged(now()), "robot: the simulation diverged")
  assert(faults == 0, "robot: " .. faults .. " MPC faults")

---------------------------------------------------------------------------------------
elseif role == "controller" then
  dt(1e-3)  -- the whole-body rate
  local hrp2 = dofile("scripts/wholebody/hrp2.lua")
  hrp2.load_plugins()
  local lcm = dofile("scripts/lcm/lcm.lua")
  local n = #hrp2.joints
  -- The posture's reference, half-sitting, as the simulator starts (hrp2.settle's q_ref).
  local probe = new("WholeBodySimulator", "probe")
  probe.urdf = hrp2.urdf
  local q_half = probe.q(now())
  local nc, nw = #probe.contacts(now()), #probe.foot_wrenches(now())
  delete(probe)
  local q_ref = {}
  for a = 1, n do q_ref[a] = q_half[7 + a] end
  local nq, nv = #q_half, 6 + n
  -- A measurement beyond what the robot can do is a broken message.
  local lower, upper = {-5, -5, -1, -1, -1, -1, -1}, {5, 5, 3, 1, 1, 1, 1}
  for _ = 1, n do lower[#lower + 1], upper[#upper + 1] = -math.pi, math.pi end          -- joints [rad]
  for _, b in ipairs{10, 10, 10, 50, 50, 50} do lower[#lower + 1], upper[#upper + 1] = -b, b end  -- root v, w
  for _ = 1, n do lower[#lower + 1], upper[#upper + 1] = -100, 100 end                  -- joints [rad/s]
  for _ = 1, nc do lower[#lower + 1], upper[#upper + 1] = 0, 1 end                      -- contact
  for i = 1, nw do
    local b = ((i - 1) % 6 < 3) and 5000 or 1000                                        -- N, N m
    lower[#lower + 1], upper[#upper + 1] = -b, b
  end
  -- Until the robot's state comes, the controller computes on half-sitting at rest (and
  -- sends nothing); the watchdog is long while the robot may pause (set up after).
  local state = lcm.subscribe(channels.state, {type = "robot_state", name = "state", nq = nq, nv = nv, contacts = nc,
                                               wrenches = nw, timeout = 60000, lower = lower, upper = upper,
                                               safe = concat(q_half, filled(nv + nc + nw, 0))})
  local switch = lcm.subscribe(channels.switch, {name = "robot_switch", size = 1, timeout = 60000, safe = {-1},
                                                 lower = {-1}, upper = {1e15}})
  local joint_q = new("Selection", "joint_q", {start = 7, length = n})
  plug(state.q, joint_q.u)
  local robot = {q = state.q, v = state.v, joint_q = joint_q.out}
  local model = new("RobotDynamics", "model", {urdf = hrp2.urdf})
  for _, f in ipairs{"r_sole", "l_sole", "chest", "waist"} do model:add_frame(f) end
  local c = hrp2.whole_body_controller(robot, model, q_ref, {compliance = with_compliance, k_z = k_z})
  local stiffness
  if with_compliance then
    stiffness = new("Selection", "stiffness_ref", {start = 0, length = n})
    plug(c.compliance.K, stiffness.u)
    group("compliance", {period = 5, latency = 5})  -- 200 Hz, its K* 5 ms later, on its own thread
    assign({c.compliance, c.support}, "compliance", {boundaries = true})
  else
    local _, k_max = hrp2.stiffness_range()
    stiffness = new("Constant", "stiffness_ref", {value = k_max})  -- unused by the robot without compliance
  end
  local opts = {divisor = 1}
  lcm.publish(state.source_tick, channels.source, opts)
  lcm.status(channels.controller_status, opts)
  sink(switch.out)
  sink(state.source_tick)

  -- 1-3. Until the robot's last state before its switch has come.
  local waited = 0
  local function ready()
    local T = switch.out(now() - 1)[1]
    return T >= 0 and state.source_tick(now() - 1) == T - 1
  end
  repeat
    run{seconds = 0.01, realtime = true}
    waited = waited + 0.01
    if waited > 90 then error("controller: no robot switch in 90 s (is the robot running on the same LCM URL?)", 0) end
  until ready()
  local T = switch.out(now() - 1)[1]
  hrp2.hold_here(c, model)  -- the CoM and the chest where the robot is
  -- The watchdog: 50 ms without a state, and then the controller holds this one.
  state.safe = concat(concat(state.q(now()), state.v(now())), concat(state.contact(now()), state.foot_wrench(now())))
  state.timeout = 50
  local pub = lcm.publish_joint_references(c.sot.tau, stiffness.out, channels.references, opts)
  local tracer = trace{name = "trace_controller", file = out .. "/controller.csv", state.source_tick, state.timed_out,
                       c.sot.tau}
  -- While the robot sets its joint stage up (not ticking: a few tenths of a second), in
  -- steps of 10 ms; then its run, with margin (a loaded robot process may run late and
  -- catch up).
  waited = 0
  repeat
    run{seconds = 0.01, realtime = true}
    waited = waited + 0.01
    if waited > 30 then error("controller: the robot did not start its run in 30 s after its switch", 0) end
    -- the robot announced a later switch (its first references lost): aim again
    local T2 = switch.out(now() - 1)[1]
    if T2 > T and state.source_tick(now() - 1) == T2 - 1 then
      T = T2
      hrp2.hold_here(c, model)
    end
  until state.source_tick(now() - 1) >= T
  local stats = run{seconds = 1.5 * seconds + 0.2, realtime = true}
  -- A robot slower than real time (an overloaded machine, a sanitizer's build) is still
  -- running: on, in steps of 0.1 s, until its states stop (the watchdog, 50 ms).
  local extra = 0
  while not state.timed_out(now() - 1) do
    run{seconds = 0.1, realtime = true}
    extra = extra + 0.1
    if extra > 600 then error("controller: the robot still runs 10 minutes after its time", 0) end
  end
  if extra > 0 then print(string.format("controller: ran %.1f s more, until the robot's states stopped", extra)) end
  tracer:close()
  print(string.format("controller: the robot's switch at its tick %d; %s", T, stats.summary))
  print(string.format("controller: states accepted %d, rejected %d; references sent %d, dropped %d", state:accepted(),
                      state.rejected(now() - 1), pub:sent(), pub:dropped()))
  if state:last_rejection() ~= "" then print("controller: last rejected state: " .. state:last_rejection()) end
  if stats.groups and stats.groups.compliance then
    local g = stats.groups.compliance
    print(string.format("controller: compliance group: compute max %.0f us, overruns %d", g.compute_max_us, g.overruns))
  end
  local m = metrics.new(out, "controller")
  m:timing("states_accepted", state:accepted(), "", "robot states accepted")
  m:timing("states_rejected", state.rejected(now() - 1), "", "robot states rejected")
  m:run_timing(stats, "1 kHz")
  m:write()

---------------------------------------------------------------------------------------
elseif role == "reference" then
  dt(1e-4)
  local hrp2 = dofile("scripts/wholebody/hrp2.lua")
  hrp2.load_plugins()
  local T = tonumber(os_util.read_file(out .. "/switch_tick") or "")
  if not T then error("reference: no " .. out .. "/switch_tick (run the robot process first)", 0) end
  local c = hrp2.balance_controller{seconds = seconds, compliance = with_compliance, k_z = k_z,
                                    metrics_window = seconds, settle_ticks = T - 1 - settle_end}
  assert(now() == T - 1)
  -- The torque references as the joint stage sees them (through the whole-body group's boundary).
  local tau_ref = E.sot_tau_to_base.out
  local tracer = trace{name = "trace_reference", file = out .. "/reference.csv", c.robot.com, c.vsa.tau, tau_ref}
  push_sequence(c.robot)
  local t0 = now()
  run{seconds = seconds}
  tracer:close()
  local rms, _, _, iterations, faults = hrp2.tracking(c.stage, t0 * dt(), now() * dt())
  print(string.format("reference: one process, switched at tick %d; torque tracking RMS %.4f N m, MPC iterations " ..
                      "%.2f, faults %d", T - 1, rms, iterations, faults))
  local m = metrics.new(out, "reference")
  m:result("switch_tick", T - 1, "", "the tick the VSAs took over")
  m:result("torque_rms", rms, "N m", "joint torque tracking over the run")
  m:result("mpc_faults", faults, "", "MPC faults")
  m:write()

---------------------------------------------------------------------------------------
else  -- compare
  local compare = dofile("scripts/regress/compare.lua")
  local function read(name)
    local t, why = compare.read_csv(out .. "/" .. name .. ".csv")
    if not t then error("compare: " .. why, 0) end
    return t
  end
  local a, b, s = read("robot"), read("controller"), read("reference")
  local _, am = metrics.read(out .. "/robot.metrics.csv")
  local _, sm = metrics.read(out .. "/reference.metrics.csv")
  local T = am.switch_tick.value
  seconds = am.seconds.value
  local function col(t, name)
    local i = t.index[name]
    if not i then error("compare: no column " .. name, 0) end
    return i
  end
  -- The loop's latency: at each robot tick where a new reference arrives, the ticks since
  -- the robot state it was computed from (the controller's trace: which state each of its
  -- ticks used). One process: 10 ticks, every time.
  local b_tick, b_src = col(b, "tick"), col(b, "state.source_tick")
  local used = {}
  for _, r in ipairs(b.rows) do used[r[b_tick]] = r[b_src] end
  local a_tick, a_src, a_to = col(a, "tick"), col(a, "references.source_tick"), col(a, "references.timed_out")
  -- The watchdog: ticks on the safe references after the first reference of the run came
  -- (the subscriber starts the run timed out, until the first one: the safe values are the
  -- references it switched on, the same values).
  local lat, prev, timeouts, fresh = {}, nil, 0, false
  for _, r in ipairs(a.rows) do
    local kb = r[a_src]
    if r[a_to] == 0 then fresh = true elseif fresh then timeouts = timeouts + 1 end
    if kb ~= prev and kb >= 0 and used[kb] and used[kb] >= T then lat[#lat + 1] = r[a_tick] - used[kb] end
    prev = kb
  end
  table.sort(lat)
  local function pct(p) return lat[math.max(1, math.ceil(p * #lat))] end
  local lat_mean = 0
  for _, x in ipairs(lat) do lat_mean = lat_mean + x / #lat end
  -- The runs side by side, tick i after each one's switch.
  local ai, si = {}, {}
  for _, k in ipairs{"robot.com[0]", "robot.com[1]", "robot.com[2]"} do ai[#ai + 1], si[#si + 1] = col(a, k), col(s, k) end
  local n = 30
  local atau, stau = {}, {}
  for j = 0, n - 1 do atau[#atau + 1], stau[#stau + 1] = col(a, "vsa.tau[" .. j .. "]"), col(s, "vsa.tau[" .. j .. "]") end
  local rows = math.min(#a.rows, #s.rows)
  local com_err, com_exc = {0, 0, 0}, {0, 0, 0}
  local sq, tau_max_err = 0, 0
  for i = 1, rows do
    local ra, rs = a.rows[i], s.rows[i]
    for k = 1, 3 do
      com_err[k] = math.max(com_err[k], math.abs((ra[ai[k]] - a.rows[1][ai[k]]) - (rs[si[k]] - s.rows[1][si[k]])))
      com_exc[k] = math.max(com_exc[k], math.abs(rs[si[k]] - s.rows[1][si[k]]))
    end
    for j = 1, n do
      local e = ra[atau[j]] - rs[stau[j]]
      sq = sq + e * e
      tau_max_err = math.max(tau_max_err, math.abs(e))
    end
  end
  local tau_rms_err = math.sqrt(sq / (rows * n))
  -- How fast the one-process torque references move (stepped at 1 kHz: over 10 ticks),
  -- per tick: what a delay of d ticks can change a reference by is d times that.
  local sref = {}
  for j = 0, n - 1 do sref[#sref + 1] = col(s, "sot_tau_to_base.out[" .. j .. "]") end
  local rate_sq, rate_max, count = 0, 0, 0
  for i = 1, rows - ms do
    for j = 1, n do
      local r = math.abs(s.rows[i + ms][sref[j]] - s.rows[i][sref[j]]) / ms
      rate_sq, rate_max, count = rate_sq + r * r, math.max(rate_max, r), count + 1
    end
  end
  local rate_rms = math.sqrt(rate_sq / count)
  local rms_a, rms_s = am.torque_rms.value, sm.torque_rms.value
  print(string.format("machine: %s", cpu_model()))
  print(string.format("two processes: the robot switched at tick %d after %.2f s on the PD; %d ticks compared", T,
                      (T - settle_end) * 1e-4, rows))
  print(string.format("loop latency (robot state -> its torque reference at the joint stage), %d references: min %d, " ..
                      "median %d, mean %.1f, p99 %d, max %d ticks (one process: 10)", #lat, lat[1] or -1, pct(0.5) or -1,
                      lat_mean, pct(0.99) or -1, lat[#lat] or -1))
  print(string.format("watchdog: %d ticks on the safe references", timeouts))
  print(string.format("CoM from its start, two processes - one: max |dx| %.4f mm, |dy| %.4f mm (the push moves it " ..
                      "%.3f mm), |dz| %.4f mm", 1e3 * com_err[1], 1e3 * com_err[2], 1e3 * com_exc[2], 1e3 * com_err[3]))
  print(string.format("delivered torques, two processes - one: rms %.4f N m, max %.4f N m; torque tracking RMS %.4f " ..
                      "vs %.4f N m (%+.1f %%)", tau_rms_err, tau_max_err, rms_a, rms_s, 100 * (rms_a / rms_s - 1)))
  local m = metrics.new(out, "two_process")
  m:timing("latency_min", lat[1], "ticks", "robot state to torque reference, min")
  m:timing("latency_median", pct(0.5), "ticks", "median")
  m:timing("latency_mean", lat_mean, "ticks", "mean")
  m:timing("latency_p99", pct(0.99), "ticks", "p99")
  m:timing("latency_max", lat[#lat], "ticks", "max")
  m:timing("watchdog_ticks", timeouts, "", "robot ticks on the safe references")
  m:timing("com_dx_mm", 1e3 * com_err[1], "mm", "CoM x, two processes - one, max")
  m:timing("com_dy_mm", 1e3 * com_err[2], "mm", "CoM y (the push), two processes - one, max")
  m:timing("com_push_mm", 1e3 * com_exc[2], "mm", "CoM y excursion, one process")
  m:timing("com_dz_mm", 1e3 * com_err[3], "mm", "CoM z, two processes - one, max")
  m:timing("tau_rms_diff", tau_rms_err, "N m", "delivered torques, two processes - one, RMS")
  m:timing("tau_max_diff", tau_max_err, "N m", "delivered torques, two processes - one, max")
  m:timing("torque_rms_two", rms_a, "N m", "torque tracking RMS, two processes")
  m:timing("torque_rms_one", rms_s, "N m", "torque tracking RMS, one process")
  m:write()
  print(string.format("the one-process torque references move at most %.4f N m per tick (rms %.5f)", rate_max, rate_rms))
  if check then
    -- The tolerances: the two-process run must be the one-process run seen through at most
    -- D = 5 ms more loop delay (5 whole-body periods; measured here: a median of one tick
    -- more, p99 under one period more, on a loaded 2-core machine). Such a delay changes a
    -- torque reference by at most D times its rate (the one-process run's, above), and the
    -- CoM's excursion along the push by about omega D of itself (the CoM task's PD, kp = 100,
    -- kd = 20: omega = 10 rad/s, so 5 %). The joint stage's tracking of its references,
    -- a property of the MPCs, moves within 10 % (the issue's tolerance for torque RMS when
    -- a latency changes) while the references come about every millisecond of the robot's
    -- time: both processes on time (two_process.sh gives them SCHED_FIFO and skips the
    -- check where it cannot; without, a late robot's catch-up bunches them and moved it
    -- up to +15 %). Structural: the loop ran (at least half of the controller's
    -- 1 kHz references reached the robot), no reference preceded its state, and the
    -- robot's watchdog never tripped once the references came.
    local D = 5 * ms
    local failures = {}
    local function expect(ok, what, ...)
      if not ok then failures[#failures + 1] = string.format(what, ...) end
    end
    expect(#lat >= 0.5 * seconds * 1000, "only %d references reached the robot in %.1f s", #lat, seconds)
    expect((lat[1] or 0) >= 1, "a reference was used %s ticks after its state", tostring(lat[1]))
    expect(timeouts == 0, "the robot's watchdog tripped: %d ticks on the safe references", timeouts)
    local omega, tick_s = 10, 1e-4  -- the CoM task's bandwidth [rad/s], the robot's tick [s]
    local com_tol = omega * D * tick_s * com_exc[2]
    expect(com_err[2] <= com_tol, "the CoM along the push differs by %.4f mm (tolerance %.4f mm)", 1e3 * com_err[2],
           1e3 * com_tol)
    expect(tau_max_err <= D * rate_max, "the delivered torques differ by up to %.4f N m (tolerance %.4f)", tau_max_err,
           D * rate_max)
    expect(tau_rms_err <= D * rate_rms, "the delivered torques differ by rms %.4f N m (tolerance %.4f)", tau_rms_err,
           D * rate_rms)
    expect(math.abs(rms_a / rms_s - 1) <= 0.10, "the torque tracking RMS moved %.1f %% (tolerance 10 %%)",
           100 * (rms_a / rms_s - 1))
    print(string.format("tolerances (5 ms more delay): CoM along the push %.4f mm, torques max %.3f / rms %.4f N m, " ..
                        "tracking RMS 10 %%", 1e3 * com_tol, D * rate_max, D * rate_rms))
    if #failures > 0 then error("two processes vs one:\n  " .. table.concat(failures, "\n  "), 0) end
    print("two processes match one within the tolerances")
  end
end
