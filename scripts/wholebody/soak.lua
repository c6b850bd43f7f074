-- A soak: the balance scenario (scripts/wholebody/balance.lua with its compliance stage, as
-- the main job runs it) kept standing for `minutes` of simulated time, as fast as possible,
-- with the process's resident memory sampled every `every` simulated seconds. A controller
-- that runs for hours must hold its memory flat: every per-tick store is bounded (the
-- TorqueMetrics keep running totals and a ring, the tracer streams to disk).
--
-- The graph is balance.lua's (settle on torque sources; the whole-body stage at 1 kHz with
-- the CoM, chest and posture tasks; the compliance stage at 200 Hz; 30 MPCs and 30 VSAs at
-- 10 kHz), built here with the same hrp2.lua functions and figures; a `force` N lateral
-- push on the waist for 0.1 s opens every sampling period, so the run keeps working.
--
--   sotvsa scripts/wholebody/soak.lua [out_dir] [minutes] [every] [bound_mb] [force]
-- defaults: out, 60 minutes, every 60 s, 4 MB, 40 N. Prints one row per sample (simulated
-- and wall time, VmRSS, its growth since the first sample, minor page faults, compute per
-- tick, torque tracking over the run so far) and fails (non-zero exit) if VmRSS grew more
-- than bound_mb after the first sample, the robot fell, or an MPC faulted.
local args = dofile("scripts/args.lua").of(arg,
  "usage: sotvsa scripts/wholebody/soak.lua [out_dir] [minutes] [every] [bound_mb] [force]")
local out = args.string(1, "out")
local minutes = args.number(2, 60, "minutes")
local every = args.number(3, 60, "every [s]")
local bound_mb = args.number(4, 4, "bound_mb")
local force = args.number(5, 40.0, "force [N]")
if not (every >= 1) then args.fail("every must be >= 1 s (a push of 0.1 s opens each period), got %g.", every) end
local periods = math.floor(minutes * 60 / every + 0.5)
if periods < 2 then
  args.fail("minutes * 60 / every must give at least 2 samples (the first is the reference), got %g.",
            minutes * 60 / every)
end
local k_z = 20000.0  -- the waist's vertical stiffness reference [N/m], as balance.lua
local os_util = dofile("scripts/os_util.lua")
os_util.mkdir(out)
dt(1e-4)

-- What the kernel reports of this process: VmRSS [kB] and the minor page faults so far.
local function read_file(path) return assert(os_util.read_file(path)) end
local function rss_kb()
  return tonumber(read_file("/proc/self/status"):match("VmRSS:%s*(%d+)"))
end
local function minor_faults() return assert(os_util.page_faults()) end
local function uptime_s() return tonumber(read_file("/proc/uptime"):match("^(%S+)")) end



local hrp2 = dofile("scripts/wholebody/hrp2.lua")
hrp2.load_plugins()
local seconds = periods * every
-- balance.lua's controller with its compliance stage. The metrics keep 1 s of samples:
-- the soak asks only whole-run questions (hrp2.tracking over the run), which their
-- running totals answer for any length.
local c = hrp2.balance_controller{seconds = seconds, compliance = true, k_z = k_z, metrics_window = 1.0}
local robot, sot, com, stage, vsa, compliance, t_switch = c.robot, c.sot, c.com, c.stage, c.vsa, c.compliance, c.t_switch

-- balance.lua's trace, decimated to 100 Hz: the tracer's ring and writer thread run the
-- whole soak too (a CSV of about 10 MB per simulated minute).
local csv = out .. "/soak.csv"
local tracer = trace{name = "trace_soak", file = csv, decimation = 100, robot.com, com.error, sot.tau, vsa.tau,
                     vsa.stiffness, robot.foot_wrenches, robot.wrench, compliance.K}

local com0 = robot.com(now())
print(string.format("soak: balance with compliance, %d periods of %g s (%g simulated minutes), a %.0f N push opening " ..
                    "each; VmRSS must not grow more than %g MB after the first sample", periods, every,
                    seconds / 60, force, bound_mb))
print(string.format("%6s %9s %9s %10s %9s %9s %9s %10s %7s", "sample", "sim [s]", "wall [s]", "VmRSS [kB]",
                    "growth", "minflt", "us/tick", "RMS [N m]", "faults"))
local rows, wall0 = {}, uptime_s()
local rss_first, worst_growth, fallen = nil, 0, nil
for p = 1, periods do
  set(robot.wrench, {0, force, 0, 0, 0, 0})
  local s1 = run{seconds = 0.1}
  set(robot.wrench, {0, 0, 0, 0, 0, 0})
  local s2 = run{seconds = every - 0.1}
  local rss, faults_so_far = rss_kb(), minor_faults()
  rss_first = rss_first or rss
  local growth = rss - rss_first
  worst_growth = math.max(worst_growth, growth)
  local rms, _, _, _, mpc_faults = hrp2.tracking(stage, t_switch * dt(), now() * dt())
  local compute = (s1.compute_mean_us * s1.ticks + s2.compute_mean_us * s2.ticks) / (s1.ticks + s2.ticks)
  local row = {p, (now() - t_switch) * dt(), uptime_s() - wall0, rss, growth, faults_so_far, compute, rms, mpc_faults}
  rows[#rows + 1] = row
  print(string.format("%6d %9.1f %9.1f %10d %+9d %9d %9.1f %10.4f %7d", table.unpack(row)))
  io.stdout:flush()
  local z = robot.com(now())[3]
  if robot.diverged(now()) or math.abs(z - com0[3]) > 0.01 or mpc_faults > 0 then
    fallen = string.format("at %.1f s: diverged %s, CoM z moved %.4f m, %d MPC faults", (now() - t_switch) * dt(),
                           tostring(robot.diverged(now())), z - com0[3], mpc_faults)
    break
  end
end
tracer:close()

local last = rows[#rows]
print(string.format("soak: %.1f simulated s in %.1f wall s (%.2f x real time); VmRSS %d kB at the first sample, " ..
                    "%d kB at the last, at most %+d kB after the first; %d minor page faults in all",
                    last[2], last[3], last[3] / last[2], rss_first, last[4], worst_growth, last[6]))
assert(not fallen, "the robot did not stand: " .. tostring(fallen))
assert(worst_growth <= bound_mb * 1024,
       string.format("VmRSS grew %d kB after the first sample (bound %g MB): something grows with the run's length",
                     worst_growth, bound_mb))
