-- The two-stage balance controller run live: paced in real time at 10 kHz, the whole-body
-- stage (1 kHz) and the compliance stage (200 Hz) in rate groups on their own threads
-- (hrp2.rate_groups), the joint stage (30 MPCs, 30 VSAs) and the simulator in the base
-- group on the run's thread. The robot settles (1 s, as fast as possible), then the
-- controller runs `seconds` in real time with a 40 N push at 0.3 s. Prints what the paced
-- run measured per group (compute, jitter, deadline misses, overruns) and the page faults
-- of its steady state, and writes <out_dir>/live.csv (1 kHz trace) and live.metrics.csv.
--
--   sotvsa scripts/wholebody/live.lua [out_dir] [seconds=20] [compliance] [fast] [inline] [lcm]
--     fast: as fast as possible instead of paced (the same values, bit for bit, when the
--     paced run had no overrun); inline: the groups on the run's thread; lcm: publish the
--     joint torques and their references (VSA_TAU, TAU_REF) and the CoM (COM) at 100 Hz on
--     $LCM_DEFAULT_URL (scripts/lcm-spy shows them)
--   Paced, it asks for SCHED_FIFO (base 80 on CPU 0, groups 70 on CPU 1) and mlockall:
--   run it as root (or with CAP_SYS_NICE and a large ulimit -l) to get them.
-- Exits non-zero if the robot falls or an MPC faults.
local out = arg and arg[1] or "out"
local seconds = tonumber(arg and arg[2] or "20")
if not seconds or seconds < 0.5 then error("seconds must be a number >= 0.5, got " .. tostring(arg and arg[2]), 0) end
local with_compliance, realtime, threads, publish = false, true, true, false
for i = 3, (arg and #arg or 0) do
  if arg[i] == "compliance" then with_compliance = true
  elseif arg[i] == "fast" then realtime = false
  elseif arg[i] == "inline" then threads = false
  elseif arg[i] == "lcm" then publish = true
  else error("unknown argument '" .. arg[i] .. "' (compliance, fast, inline, lcm)", 0) end
end
local os_util = dofile("scripts/os_util.lua")
local metrics = dofile("scripts/metrics.lua")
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

local function first_line(path) return (os_util.read_file(path) or "?"):match("[^\n]*") end
local function cpu_model() return (os_util.read_file("/proc/cpuinfo") or ""):match("model name%s*:%s*([^\n]+)") or "?" end

-- A 1 kHz trace: the same file, bit for bit, from a fast and a paced run without overrun.
local tracer = trace{name = "trace_live", file = out .. "/live.csv", decimation = 10, robot.com, c.sot.tau, c.vsa.tau,
                     c.vsa.stiffness}
run{ticks = 1}  -- the tracer's writer starts here, on this thread's CPU, not the run's
local opts = {realtime = realtime, threads = threads}
if realtime then opts.cpu, opts.priority, opts.lock_memory = 0, 80, true end
local function run_for(s) opts.seconds = s return run(opts) end
-- Warm-up: the first 0.3 s (every path taken once: solver workspaces, the tracer's ring).
local stats = {run_for(0.3 - dt())}
set(robot.wrench, {0, 40, 0, 0, 0, 0})
stats[#stats + 1] = run_for(0.1)
set(robot.wrench, {0, 0, 0, 0, 0, 0})
-- The process's page faults, and the run thread's (the main thread's: its tid is the pid).
local pid = (os_util.read_file("/proc/self/stat") or ""):match("^(%d+)")
local thread_stat = pid and ("/proc/self/task/" .. pid .. "/stat")
local minflt0, majflt0 = os_util.page_faults()
local tmin0, tmaj0 = os_util.page_faults(thread_stat)
stats[#stats + 1] = run_for(seconds - 0.4)
local minflt1, majflt1 = os_util.page_faults()
local tmin1, tmaj1 = os_util.page_faults(thread_stat)
local steady = stats[#stats]
tracer:close()

local load = first_line("/proc/loadavg")
print(string.format("machine: %s, load %s", cpu_model(), load))
print(string.format("%s run of %.1f s (%s); the steady state (the last %.1f s):", realtime and "paced" or "fast",
                    seconds, threads and "groups on their threads" or "groups inline", seconds - 0.4))
print(tostring(steady))
print(string.format("page faults in the steady state: %d minor, %d major (the run's thread: %d, %d; in its ticks: %d)",
                    minflt1 - minflt0, majflt1 - majflt0, tmin1 - tmin0, tmaj1 - tmaj0, steady.page_faults))
-- The base group's ticks over 70 us and over a period, from its compute histogram.
local function ticks_over(h, us)
  local n = h.overflow or 0
  for _, bin in ipairs(h) do if bin[1] >= us then n = n + bin[3] end end
  return n
end
print(string.format("base group: %d ticks computed over 70 us, %d over 100 us, of %d", ticks_over(steady.compute_histogram, 70),
                    ticks_over(steady.compute_histogram, 100), steady.ticks))
local window_start = math.max(c.t_switch * dt(), now() * dt() - math.min(seconds, 10) + 0.01)
local rms, _, _, iterations, faults = hrp2.tracking(c.stage, window_start, now() * dt())
-- Reproducible only if every run of it was (a late group in the warm-up or the push moves
-- the trace as much as one in the steady state).
local reproducible, late_runs = true, {}
for i, s in ipairs(stats) do
  if not s.reproducible then
    reproducible = false
    late_runs[#late_runs + 1] = string.format("run %d of %d", i, #stats)
  end
end
print(string.format("torque tracking RMS %.4f N m, MPC iterations %.2f, faults %d; reproducible: %s%s", rms, iterations,
                    faults, tostring(reproducible), reproducible and "" or " (late groups in " .. table.concat(late_runs, ", ") .. ")"))

local record = metrics.new(out, "live")
record:result("torque_rms", rms, "N m", "joint torque tracking over the last 10 s")
record:result("mpc_faults", faults, "", "MPC faults")
record:timing("base_compute_max_us", steady.compute_max_us, "us", "10 kHz group: worst compute per tick")
record:timing("base_compute_p99_us", steady.compute_p99_us, "us", "10 kHz group: p99 compute per tick")
if realtime then
  record:timing("deadline_misses", steady.deadline_misses, "", "10 kHz deadlines missed")
  record:timing("compute_overruns", steady.compute_overruns, "", "10 kHz ticks whose compute took > 100 us")
  record:timing("jitter_max_us", steady.jitter_max_us, "us", "worst wake-up lateness")
end
for name, g in pairs(steady.groups) do
  record:timing(name .. "_compute_max_us", g.compute_max_us, "us", name .. ": worst compute per tick")
  record:timing(name .. "_overruns", g.overruns + g.skipped, "", name .. ": late or skipped ticks")
end
record:timing("page_faults", (minflt1 - minflt0) + (majflt1 - majflt0), "", "page faults in the steady state")
record:timing("page_faults_run_thread", (tmin1 - tmin0) + (tmaj1 - tmaj0), "", "of the run's thread")
record:timing("page_faults_ticks", steady.page_faults, "", "of the run's thread during its ticks")
record:timing("base_ticks_over_70us", ticks_over(steady.compute_histogram, 70), "", "10 kHz ticks computed over 70 us")
record:write()

assert(not robot.diverged(now()), "the simulation diverged")
assert(faults == 0, faults .. " MPC faults")
