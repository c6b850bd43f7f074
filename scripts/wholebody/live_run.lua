-- A controller run live, paced in real time at 10 kHz, and what it measured: shared by
-- live.lua (the balance) and jump.lua live=1 (the jump).
--
--   local live = dofile("scripts/wholebody/live_run.lua")
--   local r = live.new{realtime = true, threads = true}   -- paced: SCHED_FIFO 80 on CPU 0, memory locked
--   (helpers = 1: a helper thread shares the MPC bank's solve, on CPU 1 at the same priority)
--   r:run(ticks)                  -- a run whose statistics only count for reproducibility (a warm-up)
--   r:steady(ticks)               -- the run measured: its statistics and its page faults
--   r:report()                    -- prints them; returns the figures (a table)
-- Paced, the base group's thread asks for SCHED_FIFO 80 on CPU 0 and mlockall (the rate
-- groups' threads are placed by their own options, hrp2.rate_groups): run it as root (or
-- with CAP_SYS_NICE and a large ulimit -l) to get them; otherwise it says so and goes on.
local os_util = dofile("scripts/os_util.lua")
local live = {}
live.__index = live

function live.new(o)
  local self = setmetatable({runs = {}}, live)
  self.realtime = o.realtime ~= false
  self.threads = o.threads ~= false
  self.options = {realtime = self.realtime, threads = self.threads, helpers = o.helpers or 0}
  if self.realtime then self.options.cpu, self.options.priority, self.options.lock_memory = 0, 80, true end
  if self.realtime and self.options.helpers > 0 then self.options.helper_cpu = 1 end
  return self
end

function live:run(ticks)
  self.options.ticks = ticks
  local s = run(self.options)
  self.runs[#self.runs + 1] = s
  return s
end

-- The run measured, with the page faults of the process and of the run's thread (the
-- main thread: its tid is the pid) around it.
function live:steady(ticks)
  local pid = (os_util.read_file("/proc/self/stat") or ""):match("^(%d+)")
  local thread_stat = pid and ("/proc/self/task/" .. pid .. "/stat")
  local minflt0, majflt0 = os_util.page_faults()
  local tmin0, tmaj0 = os_util.page_faults(thread_stat)
  self.stats = self:run(ticks)
  local minflt1, majflt1 = os_util.page_faults()
  local tmin1, tmaj1 = os_util.page_faults(thread_stat)
  self.faults = {minor = minflt1 - minflt0, major = majflt1 - majflt0, thread_minor = tmin1 - tmin0,
                 thread_major = tmaj1 - tmaj0}
  return self.stats
end

-- The base group's ticks that computed for at least `us`, from its compute histogram.
local function ticks_over(h, us)
  local n = h.overflow or 0
  for _, bin in ipairs(h) do if bin[1] >= us then n = n + bin[3] end end
  return n
end

local function first_line(path) return (os_util.read_file(path) or "?"):match("[^\n]*") end
local function cpu_model() return (os_util.read_file("/proc/cpuinfo") or ""):match("model name%s*:%s*([^\n]+)") or "?" end

-- Prints the machine, the steady run's statistics, its page faults and whether every run
-- was reproducible (a late group in a warm-up moves the values as much as one later).
function live:report(label)
  local s, f = self.stats, self.faults
  print(string.format("machine: %s, load %s", cpu_model(), first_line("/proc/loadavg")))
  print(string.format("%s: %s run (%s); the steady state (%d ticks):", label, self.realtime and "paced" or "fast",
                      self.threads and "groups on their threads" or "groups inline", s.ticks))
  print(tostring(s))
  print(string.format("page faults in the steady state: %d minor, %d major (the run's thread: %d, %d; in its ticks: %d)",
                      f.minor, f.major, f.thread_minor, f.thread_major, s.page_faults))
  local over70, over100 = ticks_over(s.compute_histogram, 70), ticks_over(s.compute_histogram, 100)
  print(string.format("base group: %d ticks computed over 70 us, %d over 100 us, of %d", over70, over100, s.ticks))
  local reproducible, late = true, {}
  for i, r in ipairs(self.runs) do
    if not r.reproducible then
      reproducible = false
      late[#late + 1] = string.format("run %d of %d", i, #self.runs)
    end
  end
  self.reproducible = reproducible
  return {reproducible = reproducible, late = late, over70 = over70, over100 = over100,
          reproducible_text = tostring(reproducible) .. (reproducible and "" or " (late groups in " .. table.concat(late, ", ") .. ")")}
end

-- The figures of a live run, into a metrics record (scripts/metrics.lua): wall-clock
-- timings, reported, never compared.
function live:record(record, figures)
  local s, f = self.stats, self.faults
  record:timing("base_compute_max_us", s.compute_max_us, "us", "10 kHz group: worst compute per tick")
  record:timing("base_compute_p99_us", s.compute_p99_us, "us", "10 kHz group: p99 compute per tick")
  if self.realtime then
    record:timing("deadline_misses", s.deadline_misses, "", "10 kHz deadlines missed")
    record:timing("compute_overruns", s.compute_overruns, "", "10 kHz ticks whose compute took > 100 us")
    record:timing("jitter_max_us", s.jitter_max_us, "us", "worst wake-up lateness")
  end
  for name, g in pairs(s.groups) do
    record:timing(name .. "_compute_max_us", g.compute_max_us, "us", name .. ": worst compute per tick")
    record:timing(name .. "_overruns", g.overruns + g.skipped, "", name .. ": late or skipped ticks")
    record:timing(name .. "_compute_overruns", g.compute_overruns, "", name .. ": late by its own compute")
  end
  record:timing("page_faults", f.minor + f.major, "", "page faults in the steady state")
  record:timing("page_faults_run_thread", f.thread_minor + f.thread_major, "", "of the run's thread")
  record:timing("page_faults_ticks", s.page_faults, "", "of the run's thread during its ticks")
  record:timing("base_ticks_over_70us", figures.over70, "", "10 kHz ticks computed over 70 us")
end

return live
