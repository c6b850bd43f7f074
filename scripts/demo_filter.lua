-- A small graph that shows the kernel at work: a pulse-train reference feeds a
-- first-order low-pass filter built from a feedback loop through an integrator
-- (x' = (r - x) / T), and a tracer records both; then the run is plotted.
--
--   sotvsa scripts/demo_filter.lua [out_dir]
local os_util = dofile("scripts/os_util.lua")
local metrics = dofile("scripts/metrics.lua")
local out = arg and arg[1] or "out"
os_util.mkdir(out)

load_plugin("std")
dt(1e-4)                                                  -- 10 kHz base rate

local ref = new("PulseTrain", "ref", {amplitude = 10, period = 0.1, duty = 0.5, start = 0.01})
local err = new("Sum", "err", {sign = -1})                -- r - x
local gain = new("Gain", "gain", {k = 1 / 0.01})          -- time constant T = 10 ms
local x = new("Integrator", "filter")                     -- unit delay: breaks the loop
plug(ref.out, err.a)
plug(x.x, err.b)
plug(err.out, gain.u)
plug(gain.out, x.u)
sink(x.x)

trace{ref.out, x.x, file = out .. "/demo_filter.csv"}
-- Check against the closed form: k ticks after a step of 10 (the first edge is at
-- tick 100), x = 10 (1 - (1 - dt/T)^k). A state is read at the current tick.
local k = 200
run{ticks = 100 + k}
local expected = 10 * (1 - (1 - 1e-4 / 0.01) ^ k)
local got = x.x(now())[1]
print(string.format("filter %d ticks after the edge: %.9f (closed form %.9f)", k, got, expected))
assert(math.abs(got - expected) < 1e-9, "the filter does not match its closed form")

local stats = run{seconds = 0.3 - 300 * dt()}
print(stats.summary)
local record = metrics.new(out, "demo_filter")
record:result("x_200_ticks_after_edge", got, "", "the filter 200 ticks after the first edge")
record:result("closed_form_error", math.abs(got - expected), "", "against 10 (1 - (1 - dt/T)^200)")
record:result("x_end", x.x(now())[1], "", "the filter at 0.3 s")
record:result("ticks", stats.ticks, "", "ticks of the second run")
record:timing("tick_us", stats.compute_mean_us, "us", "compute per tick")
record:write()

dot(out .. "/demo_filter.png")
os_util.plot(out .. "/demo_filter.csv", out .. "/demo_filter_plot.png", "pulse train through a first-order filter",
             {"ref.out[0],filter.x[0]=value"})
