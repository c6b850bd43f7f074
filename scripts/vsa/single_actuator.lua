-- The paper's single-actuator experiments (§V-A), AwAS and MACCEPA side by side in one
-- graph, at 10 kHz with each MPC re-solved every tick (horizon 25, at most 50 DDP
-- iterations):
--   A1   degree-3 polynomial torque reference
--   A2   10 N m pulse train
--   A3   constant 5 N m reference, 5 N m static disturbance at the output at t = 30 ms
--   Fig8 pulse train, free stiffness (w_K = 0) vs constant stiffness reference
-- Each writes out/vsa_<scenario>.csv, a plot out/vsa_<scenario>.png and its figures in
-- out/vsa_<scenario>.metrics.csv (scripts/metrics.lua), and prints them.
--
--   sotvsa scripts/vsa/single_actuator.lua [out_dir] [scenario ...]   (all four if none)
local joint = dofile("scripts/vsa/joint.lua")
local os_util = dofile("scripts/os_util.lua")
local metrics = dofile("scripts/metrics.lua")

local out = arg and arg[1] or "out"
local known = {A1 = true, A2 = true, A3 = true, Fig8 = true}
local wanted = {}
for i = 2, #(arg or {}) do
  if not known[arg[i]] then
    error(string.format("no scenario '%s': give some of A1 A2 A3 Fig8, or none for all four " ..
                        "(sotvsa scripts/vsa/single_actuator.lua [out_dir] [scenario ...])", arg[i]), 0)
  end
  wanted[arg[i]] = true
end
local all = next(wanted) == nil
os_util.mkdir(out)
dt(1e-4)

local function plot(csv, png, title, joints)
  local torque, stiffness, spring = {"ref.out[0]"}, {}, {}
  for _, j in ipairs(joints) do
    torque[#torque + 1] = j.sim.name .. ".tau[0]"
    stiffness[#stiffness + 1] = j.sim.name .. ".K[0]"
    spring[#spring + 1] = j.sim.name .. ".x[0]"
    spring[#spring + 1] = j.sim.name .. ".x[1]"
  end
  os_util.plot(csv, png, title, {table.concat(torque, ",") .. "=torque [N m]",
                                 table.concat(stiffness, ",") .. "=stiffness [N m/rad]",
                                 table.concat(spring, ",") .. "=spring x1 [rad], x2 [m]"})
end

-- Fig. 8 as the paper compares it: the torque error of free against constant stiffness,
-- and the stiffness each ends up with.
local function plot_fig8(csv, png, joints)
  local err, stiffness, spring, gain = {}, {}, {}, {}
  local const_of = {}
  for _, j in ipairs(joints) do if j.label == "constant" then const_of[j.sim.model] = j end end
  for _, j in ipairs(joints) do
    local legend = j.sim.model .. " (" .. j.label .. " stiffness)"  -- no comma: it separates curves
    err[#err + 1] = "ref.out[0]-" .. j.sim.name .. ".tau[0]:" .. legend
    stiffness[#stiffness + 1] = j.sim.name .. ".K[0]:" .. legend
    if j.label == "free" then
      spring[#spring + 1] = j.sim.name .. ".x[1]:" .. j.sim.model .. " (free stiffness)"
      local c = const_of[j.sim.model]
      -- constant's torque minus free's: > 0 on a rise, < 0 on a fall where free stiffness lags
      if c then
        gain[#gain + 1] = c.sim.name .. ".tau[0]-" .. j.sim.name .. ".tau[0]:" .. j.sim.model ..
                          " (> 0 rising or < 0 falling: free lags)"
      end
    end
  end
  os_util.plot(csv, png, "Fig. 8: 10 N m pulses, free against constant stiffness",
               {table.concat(err, ",") .. "=torque error [N m]",
                table.concat(gain, ",") .. "=torque: constant minus free [N m]",
                table.concat(stiffness, ",") .. "=stiffness [N m/rad]",
                table.concat(spring, ",") .. "=spring position x2 [m]"})
end

-- Report one joint's run into the scenario's metrics (m): t0 the scenario start,
-- duration, optional disturbance time (then also the deviation after it, the recovery to
-- within 2 % of the reference and the offset left at the end).
local function report(record, scenario, j, label, t0, duration, t_dist, ref_level)
  local m = j.metrics
  local steps = m:steps(1.0)
  local worst_rise, max_over = 0, 0
  for _, s in ipairs(steps) do
    if s[4] < 0 then worst_rise = math.huge else worst_rise = math.max(worst_rise, s[4]) end
    max_over = math.max(max_over, s[5])
  end
  local e = m:errors(t0, t0 + duration)
  local band = t_dist and 0.02 * math.abs(ref_level) or nil
  local rec = t_dist and m:recovery(t_dist, band) or nil
  if rec and rec < 0 then rec = nil end  -- never back within the band
  local sol = m:solver()
  local row = {
    scenario, j.sim.model, label,
    #steps > 0 and string.format("%.2f", worst_rise * 1e3) or "",
    #steps > 0 and string.format("%.1f", max_over * 100) or "",
    string.format("%.3f", e[1]), string.format("%.3f", e[2]),
    t_dist and (rec and string.format("%.2f", rec * 1e3) or "never") or "",
    string.format("%.2f", sol[1]), string.format("%d", sol[2]),
    string.format("%.1f", sol[3]), string.format("%.1f", sol[4]), string.format("%d", sol[5]),
  }
  print(string.format("  %-5s %-8s %-9s rise97 %6s ms  overshoot %5s %%  rms %6s  peak %6s N m  recovery %6s ms  " ..
                      "iter %s/%s  solve %s/%s us  faults %s", table.unpack(row)))
  local function result(what, v, unit, text) record:result(j.name .. "." .. what, v, unit, text) end
  if #steps > 0 then
    result("rise_97_worst_ms", worst_rise * 1e3, "ms", "rise to 97 % of the step, worst pulse")
    result("overshoot_max_pct", max_over * 100, "%", "overshoot, worst pulse")
  end
  result("rms_error", e[1], "N m", "RMS torque error over the run")
  result("peak_error", e[2], "N m", "peak torque error over the run")
  if t_dist then
    local after = m:errors(t_dist, t0 + duration)
    local tail = m:errors(t0 + duration - 0.01, t0 + duration)
    result("deviation_peak", after[2], "N m", "peak torque error after the disturbance")
    result("recovery_ms", rec and rec * 1e3, "ms",
           rec and "back within 2 % of the reference after the disturbance, for good" or "never back within 2 %")
    result("offset_end", tail[1], "N m", "RMS torque error over the last 10 ms")
  end
  result("iterations_mean", sol[1], "", "DDP iterations per tick, mean")
  result("iterations_max", sol[2], "", "DDP iterations per tick, max")
  result("faults", sol[5], "", "ticks with a safe command held")
  result("K_end", j.sim.K(now())[1], "N m/rad", "spring stiffness at the end")
  record:timing(j.name .. ".solve_mean_us", sol[3], "us", "MPC solve, mean")
  record:timing(j.name .. ".solve_max_us", sol[4], "us", "MPC solve, max")
  return {rise = worst_rise, overshoot = max_over, rms = e[1], peak = e[2], recovery = rec, faults = sol[5],
          steps = steps}
end

-- A.3 as the paper's Fig. 4: the torque through the disturbance, with and without the
-- torque-offset observer, and the disturbance against the observer's estimate.
local function plot_a3(csv, png, joints)
  local torque, offset = {"ref.out[0]:reference"}, {}
  for _, j in ipairs(joints) do
    if not j.link_disturbance then
      torque[#torque + 1] = j.sim.name .. ".tau[0]:" .. j.sim.model .. " (" .. j.label .. ")"
      if j.mpc.observer_rate > 0 then
        offset[#offset + 1] = j.mpc.name .. ".tau_offset[0]:" .. j.sim.model .. " observer's estimate"
      end
    end
  end
  table.insert(offset, 1, joints[1].name .. "_dist.out[0]:disturbance at the output")
  os_util.plot(csv, png, "A.3: 5 N m static disturbance at 30 ms on a constant 5 N m reference",
               {table.concat(torque, ",") .. "=measured torque [N m]",
                table.concat(offset, ",") .. "=torque offset [N m]"})
end

-- Fig. 8's verdict in numbers, per joint: the first and the third pulse's RMS error (does
-- free stiffness gain or lose as it moves?), and, once per actuator, what the stiffness
-- motor can add to a 10 N m torque's rise at its rate limit against motor 1
-- (VsaSimulator:torque_rates).
local function fig8_figures(record, j, t0)
  local m = j.metrics
  -- the pulses are up at 5-25, 45-65 and 85-105 ms; each window ends a tick before the next edge
  local first, last = m:errors(t0 + 0.005, t0 + 0.0249), m:errors(t0 + 0.085, t0 + 0.1049)
  record:result(j.name .. ".rms_first_pulse", first[1], "N m", "RMS torque error over the first pulse (5-25 ms)")
  record:result(j.name .. ".rms_last_pulse", last[1], "N m", "RMS torque error over the last pulse (85-105 ms)")
  print(string.format("        first pulse rms %.3f N m, last %.3f N m", first[1], last[1]))
  if j.label == "free" then
    local rates = j.sim:torque_rates(10)
    record:result(j.sim.model .. ".stiffness_motor_share_pct", 100 * rates[2] / rates[1], "%",
                  "torque rate the stiffness motor adds at its rate limit, of motor 1's, at 10 N m")
    print(string.format("        at 10 N m: motor 1 gives %.0f N m/s, the stiffness motor %.1f N m/s (%.2f %%)",
                        rates[1], rates[2], 100 * rates[2] / rates[1]))
  end
end

local results = {}

-- Build joints for each (actuator, stiffness mode), run, report, plot, clean up.
local function scenario(name, duration, make_ref, setup, variants)
  if not (all or wanted[name]) then return end
  print("== " .. name)
  local t0 = time()
  local ref = make_ref(t0)
  local joints, extra = {}, {ref}
  for _, v in ipairs(variants) do
    local j = joint.build{name = v.name, model = v.model, K_ref = v.K_ref, observer_rate = v.observer_rate}
    if v.feedforward ~= nil then j.mpc.feedforward = v.feedforward end
    j.link_disturbance = v.link_disturbance
    joint.reference(j, ref.out)
    if setup then
      for _, e in ipairs(setup(j, t0) or {}) do extra[#extra + 1] = e end
    end
    j.label = v.label or "free"
    joints[#joints + 1] = j
  end
  local traced = {ref.out}
  for _, j in ipairs(joints) do
    for _, s in ipairs({j.sim.tau, j.sim.K, j.sim.x, j.mpc.iterations, j.mpc.solve_us}) do traced[#traced + 1] = s end
    if name == "A3" then traced[#traced + 1] = j.mpc.tau_offset end
  end
  for _, e in ipairs(extra) do
    if e ~= ref and name == "A3" then traced[#traced + 1] = e.out end
  end
  local csv = string.format("%s/vsa_%s.csv", out, name)
  local tracer = trace{name = "trace_" .. name, file = csv, table.unpack(traced)}
  run{seconds = duration}
  results[name] = {}
  local record = metrics.new(out, "vsa_" .. name)
  for _, j in ipairs(joints) do
    results[name][j.name] = report(record, name, j, j.label, t0, duration, name == "A3" and t0 + 0.03 or nil,
                                   ref.out(now())[1])
    if name == "Fig8" then fig8_figures(record, j, t0) end
  end
  record:write()
  tracer:close()
  delete(tracer)
  if name == "Fig8" then
    plot_fig8(csv, string.format("%s/vsa_%s.png", out, name), joints)
  elseif name == "A3" then
    plot_a3(csv, string.format("%s/vsa_%s.png", out, name), joints)
  else
    plot(csv, string.format("%s/vsa_%s.png", out, name), "scenario " .. name, joints)
  end
  for _, j in ipairs(joints) do joint.remove(j) end
  for _, e in ipairs(extra) do delete(e) end
end

local both = {{name = "awas", model = "AwAS"}, {name = "maccepa", model = "MACCEPA"}}

-- A1: tau*(t) = 100 (s - 3 s^2 + 2 s^3), s = t / 0.1 s: 0 -> 9.6 -> -9.6 -> 0 N m.
scenario("A1", 0.1, function(t0)
  return new("Polynomial", "ref", {coefficients = {0, 1000, -30000, 200000}, start = t0, stop = t0 + 0.1})
end, nil, both)

-- A2: 10 N m pulses, 20 ms on, 20 ms off, the first at 5 ms.
scenario("A2", 0.125, function(t0)
  return new("PulseTrain", "ref", {amplitude = 10, period = 0.04, duty = 0.5, start = t0 + 0.005})
end, nil, both)

-- A3 (§V-A 3): 5 N m held from rest, then a static 5 N m at the actuator's output from
-- 30 ms (VsaSimulator.tau_out: in parallel with the spring, so the measured torque
-- sees it and the spring law does not). The MPC knows the measured spring state and
-- torque; the link-acceleration feed-forward (on) carries only the link's motion. With
-- the torque-offset observer (observer_rate) the spring takes tau* - d and the torque
-- comes back; without it (no integral action) a 5 N m offset stays. `awas_link` is the
-- former setup for comparison: the same 5 N m on the link (tau_ext), which the spring
-- feels only through the link's acceleration, and the feed-forward cancels.
-- [1/s]: 0.83 ms, 3.3 ms to 2 % of a step alone. The fastest AwAS recovery of a sweep
-- over 700-1500 (docs/results.md, A.3): slower, the estimate lags; faster, the spring
-- overshoots its return.
local observer_rate = 1200
scenario("A3", 0.08, function() return new("Constant", "ref", {value = {5}}) end, function(j, t0)
  j.sim:rest_at_torque(5)
  local d = new("Step", j.name .. "_dist", {amplitude = 5, start = t0 + 0.03})
  plug(d.out, j.link_disturbance and j.sim.tau_ext or j.sim.tau_out)
  return {d}
end, {
  {name = "awas", model = "AwAS", label = "observer", observer_rate = observer_rate},
  {name = "awas_noobs", model = "AwAS", label = "no observer"},
  {name = "maccepa", model = "MACCEPA", label = "observer", observer_rate = observer_rate},
  {name = "maccepa_noobs", model = "MACCEPA", label = "no observer"},
  {name = "awas_link", model = "AwAS", label = "on the link", link_disturbance = true},
})

-- Fig. 8: the pulse train with free stiffness vs a constant stiffness reference K0, the
-- stiffness at rest at mid-range x2 (read from a simulator at rest).
local function rest_stiffness(model)
  local probe = new("VsaSimulator", "probe", {model = model})
  local k = probe.K(now())[1]
  delete(probe)
  return k
end
scenario("Fig8", 0.125, function(t0)
  return new("PulseTrain", "ref", {amplitude = 10, period = 0.04, duty = 0.5, start = t0 + 0.005})
end, nil, {
  {name = "awas_free", model = "AwAS", label = "free"},
  {name = "awas_const", model = "AwAS", K_ref = rest_stiffness("AwAS"), label = "constant"},
  {name = "maccepa_free", model = "MACCEPA", label = "free"},
  {name = "maccepa_const", model = "MACCEPA", K_ref = rest_stiffness("MACCEPA"), label = "constant"},
})

return results
