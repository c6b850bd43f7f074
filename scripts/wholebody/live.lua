-- The two-stage balance controller run live: paced in real time at 10 kHz, the whole-body
-- stage (1 kHz) and the compliance stage (200 Hz) in rate groups on their own threads
-- (hrp2.rate_groups), the joint stage (30 MPCs, 30 VSAs) and the simulator in the base
-- group on the run's thread. The robot settles (1 s, as fast as possible), then the
-- controller runs `seconds` in real time with a 40 N push at 0.3 s. Prints what the paced
-- run measured per group (compute, jitter, deadline misses, overruns) and the page faults
-- of its steady state, and writes <out_dir>/live.csv (1 kHz trace) and live.metrics.csv.
--
--   sotvsa scripts/wholebody/live.lua [out_dir] [seconds=20] [compliance] [fast] [inline] [lcm] [helpers]
--     fast: as fast as possible instead of paced (the same values, bit for bit, when the
--     paced run had no overrun); inline: the groups on the run's thread; lcm: publish the
--     joint torques and their references (VSA_TAU, TAU_REF) and the CoM (COM) at 100 Hz on
--     $LCM_DEFAULT_URL (scripts/lcm-spy shows them); helpers: a helper thread (CPU 1 when
--     paced) shares the MPC bank's lane groups inside the tick (the same values)
--   Paced, it asks for SCHED_FIFO (base 80 on CPU 0, groups 70 on CPU 1) and mlockall:
--   run it as root (or with CAP_SYS_NICE and a large ulimit -l) to get them.
-- Exits non-zero if the robot falls or an MPC faults.
local out = arg and arg[1] or "out"
local seconds = tonumber(arg and arg[2] or "20")
if not seconds or seconds < 0.5 then error("seconds must be a number >= 0.5, got " .. tostring(arg and arg[2]), 0) end
local with_compliance, realtime, threads, publish, helpers = false, true, true, false, 0
for i = 3, (arg and #arg or 0) do
  if arg[i] == "compliance" then with_compliance = true
  elseif arg[i] == "fast" then realtime = false
  elseif arg[i] == "inline" then threads = false
  elseif arg[i] == "lcm" then publish = true
  elseif arg[i] == "helpers" then helpers = 1
  else error("unknown argument '" .. arg[i] .. "' (compliance, fast, inline, lcm, helpers)", 0) end
end
local os_util = dofile("scripts/os_util.lua")
local metrics = dofile("scripts/metrics.lua")
local live = dofile("scripts/wholebody/live_run.lua")
os_util.mkdir(out)
dt(1e-4)
local hrp2 = dofile("scripts/wholebody/hrp2.lua")
hrp2.load_plugins()

-- Paced: the base group on CPU 0 at SCHED_FIFO 80, the groups' threads on CPU 1 at 70
-- (where the process may: otherwise it says so and runs at normal priority).
local c = hrp2.balance_controller{seconds = seconds, compliance = with_compliance, rate_groups = {cpu = 1, priority = 70},
                                  metrics_window = math.min(seconds, 10)}
local robot = c.robot
if publish then  -- base-group signals: the publisher ticks at 10 kHz (divisor 100: 100 Hz)
  load_plugin("lcm")
  local lcm = dofile("scripts/lcm/lcm.lua")
  lcm.publish(c.vsa.tau, "VSA_TAU", {divisor = 100})
  lcm.publish(E.sot_tau_to_base.out, "TAU_REF", {divisor = 100})  -- sot.tau as the base group sees it
  lcm.publish(robot.com, "COM", {divisor = 100})
end

-- A 1 kHz trace: the same file, bit for bit, from a fast and a paced run without overrun.
local tracer = trace{name = "trace_live", file = out .. "/live.csv", decimation = 10, robot.com, c.sot.tau, c.vsa.tau,
                     c.vsa.stiffness}
run{ticks = 1}  -- the tracer's writer starts here, on this thread's CPU, not the run's
local r = live.new{realtime = realtime, threads = threads, helpers = helpers}
local function ticks(s) return math.floor(s / dt() + 0.5) end
-- Warm-up: the first 0.3 s (every path taken once: solver workspaces, the tracer's ring).
r:run(ticks(0.3) - 1)
set(robot.wrench, {0, 40, 0, 0, 0, 0})
r:run(ticks(0.1))
set(robot.wrench, {0, 0, 0, 0, 0, 0})
r:steady(ticks(seconds - 0.4))
tracer:close()
local figures = r:report(string.format("balance%s, %.1f s", with_compliance and " with compliance" or "", seconds))
local window_start = math.max(c.t_switch * dt(), now() * dt() - math.min(seconds, 10) + 0.01)
local rms, _, _, iterations, faults = hrp2.tracking(c.stage, window_start, now() * dt())
print(string.format("torque tracking RMS %.4f N m, MPC iterations %.2f, faults %d; reproducible: %s", rms, iterations,
                    faults, figures.reproducible_text))

local record = metrics.new(out, "live")
record:result("torque_rms", rms, "N m", "joint torque tracking over the last 10 s")
record:result("mpc_faults", faults, "", "MPC faults")
r:record(record, figures)
record:write()

assert(not robot.diverged(now()), "the simulation diverged")
assert(faults == 0, faults .. " MPC faults")
