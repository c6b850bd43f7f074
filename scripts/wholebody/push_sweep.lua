-- The push sweep (docs/hqp.md sec. 6.8): for each whole-body stage, the largest sideways
-- 0.1 s push on the waist (balance.lua's scenario and profile) that the robot survives
-- without stepping, found by bisection on the force, against the bound of a linear
-- inverted pendulum with the robot's mass and CoM height, driven by the same push with its
-- CoP on the support's edge from the onset (CapturePointCom:push_bound, closed form).
--
-- "Survives" is judged from the simulator's contact data (balance.lua contact_check,
-- scripts/wholebody/push_contact.lua): no sole corner leaves the ground, each sole keeps
-- 2 % of the weight, no sole slips 1 mm, and the run's own checks pass (it does not fall,
-- the CoM comes back). Each run is its own process: balance.lua <dir>/<stage>/<force> 2.5 <force> ...
--
--   sotvsa scripts/wholebody/push_sweep.lua [out_dir] [stage ...] [resolution=N]
-- stages (all by default): default, equality, constrained, constrained_margins, capture_point, capture_point_am,
-- capture_point_am_rate, capture_point_am_yield, capture_point_am_rate10, capture_point_am_2khz,
-- capture_point_am_moments, capture_point_am_diamond, capture_point_am_diamond_light,
-- capture_point_am_diamond_light_viability,
-- capture_point_am_diamond_moments.
-- Writes <out_dir>/push_sweep.csv (every run) and push_sweep.md (the table), prints both.
local os_util = dofile("scripts/os_util.lua")
local metrics = dofile("scripts/metrics.lua")
local usage = "usage: sotvsa scripts/wholebody/push_sweep.lua [out_dir] [stage ...] [resolution=N]"

-- The stages compared, each as balance.lua's options.
local cp_am = {"constrained", "min_normal_force=80", "sole_margin=0.02", "sole_margin_x=0.1", "capture_point",
               "cp_margin=0.037", "angular_momentum=3"}
local function with(options, extra)  -- a copy of options with extra appended
  local o = {table.unpack(options)}
  o[#o + 1] = extra
  return o
end
local cp_am_diamond = {"constrained", "min_normal_force=80", "cop_region=diamond", "min_corner_force=10", "capture_point",
                       "cp_margin=0.033", "angular_momentum=3"}
local stages = {
  -- balance.lua's default (stage=best, since session 16): the same options as
  -- capture_point_am_diamond_light_viability below, given by no option at all
  {name = "default", what = "balance.lua's default (stage=best: the light diamond stage + com_viability)", options = {}},
  -- balance.lua's default before session 16
  {name = "equality", what = "equality-only stage (stage=equality)", options = {"stage=equality"}},
  {name = "constrained", what = "constrained stage (wrench cones)", options = {"constrained"}},
  -- the solver's margins of the capture-point stages alone: the sole rectangle 20 mm inside
  -- its side edges and 100 mm inside its front and back ones (a foot on 4 compliant corners
  -- keeps them all down only while |c_x| / X + |c_y| / Y < 1), 80 N at least per sole
  {name = "constrained_margins", what = "constrained stage, soles with margins",
   options = {"constrained", "min_normal_force=80", "sole_margin=0.02", "sole_margin_x=0.1"}},
  -- the capture-point law on it, its CoP box 37 mm inside the soles' hull (what those
  -- margins let the two soles' CoP reach: docs/hqp.md sec. 6.9)
  {name = "capture_point", what = "constrained + capture-point CoM law",
   options = {"constrained", "min_normal_force=80", "sole_margin=0.02", "sole_margin_x=0.1", "capture_point",
              "cp_margin=0.037"}},
  -- and the angular momentum damped in the chest's level, L' = -3 L, the law's CoM
  -- acceleration keeping the CoP put while it is
  {name = "capture_point_am", what = "constrained + capture-point law + angular momentum (L' = -3 L)",
   options = cp_am},
  -- the same with each joint's torque bounded by what its VSA reaches within the stage's
  -- period and latency at its motor limits (docs/hqp.md sec. 6.12); with the cones winning
  -- where the bounds and they cannot both hold; over 10 ms, the joint stage's lag
  {name = "capture_point_am_rate", what = "the same, torques within the actuators' reach (rate_torque_limits)",
   options = with(cp_am, "rate_torque_limits")},
  {name = "capture_point_am_yield", what = "the same, the cones first where both cannot hold (rate_yield)",
   options = with(cp_am, "rate_yield")},
  {name = "capture_point_am_rate10", what = "the same, the actuators' reach over 10 ms (rate_horizon=0.01)",
   options = with(cp_am, "rate_horizon=0.01")},
  -- the same with the whole-body stage at 2 kHz (0.5 ms from the state to the torques)
  {name = "capture_point_am_2khz", what = "the same, whole-body stage at 2 kHz", options = with(cp_am, "wholebody_hz=2000")},
  -- the same with each sole's moments at its centre weighted into the last level
  -- (docs/hqp.md sec. 6.13: it leaves the margins' jumps as they were, they come from the
  -- angular-momentum level)
  {name = "capture_point_am_moments", what = "capture-point law + AM, each sole's moments in the regularisation (moment_weight 1)",
   options = with(with(cp_am, "regularisation=torque_and_moments"), "moment_weight=1")},
  -- the whole soles with the diamond CoP region instead of the margins: every corner of the
  -- 4-spring foot >= 10 N; the law's box 33 mm inside the hull, 7 mm inside what the soles
  -- reach with 80 N on the near one (docs/hqp.md sec. 6.13)
  {name = "capture_point_am_diamond", what = "constrained + capture-point law + AM, diamond CoP rows (corners >= 10 N)",
   options = cp_am_diamond},
  -- the same with the near sole let down to 40 N, each corner >= 7.5 N: the soles reach
  -- 15.6 mm inside the hull, the law's box 22 mm inside (6.4 mm of slack, as above)
  {name = "capture_point_am_diamond_light", what = "the diamond stage, 40 N per sole, corners >= 7.5 N, the box 22 mm inside",
   options = {"constrained", "min_normal_force=40", "cop_region=diamond", "min_corner_force=7.5", "capture_point",
              "cp_margin=0.022", "angular_momentum=3"}},
  -- the light diamond stage with the CoM kept viable: its x, y acceleration bounded so that,
  -- held 1 ms, the capture point stays in the law's box (docs/hqp.md sec. 6.14)
  {name = "capture_point_am_diamond_light_viability", what = "the light diamond stage + the CoM kept viable (com_viability, h = 1 ms)",
   options = {"constrained", "min_normal_force=40", "cop_region=diamond", "min_corner_force=7.5", "capture_point",
              "cp_margin=0.022", "angular_momentum=3", "com_viability"}},
  {name = "capture_point_am_diamond_moments", what = "the diamond stage, each sole's moments in the regularisation (moment_weight 1)",
   options = with(with(cp_am_diamond, "regularisation=torque_and_moments"), "moment_weight=1")},
}
local by_name = {}
for _, s in ipairs(stages) do by_name[s.name] = s end

local out, chosen, resolution = "out/push_sweep", {}, 5.0
for i = 1, (arg and #arg or 0) do
  local r = arg[i]:match("^resolution=(.+)$")
  if r then
    resolution = tonumber(r) or error("resolution must be a number of newtons, got '" .. r .. "'. " .. usage, 0)
  elseif by_name[arg[i]] then
    chosen[#chosen + 1] = by_name[arg[i]]
  elseif i == 1 then
    out = arg[i]
  else
    error("unknown stage '" .. arg[i] .. "' (default, equality, constrained, constrained_margins, capture_point, capture_point_am, capture_point_am_rate, capture_point_am_yield, capture_point_am_rate10, capture_point_am_2khz, capture_point_am_moments, capture_point_am_diamond, capture_point_am_diamond_light, capture_point_am_diamond_light_viability, capture_point_am_diamond_moments). " .. usage, 0)
  end
end
if #chosen == 0 then chosen = stages end
if not (resolution > 0) then error("resolution must be > 0 N. " .. usage, 0) end
os_util.mkdir(out)
local sotvsa = arg[-1] or "build/bin/sotvsa"
local seconds, duration = 2.5, 0.1  -- balance.lua's push: 0.3 s after the switch, 0.1 s

-- One run: did the feet hold, and its figures (nil where the run failed before writing them).
local function run(stage, force)
  local dir = string.format("%s/%s/%.1f", out, stage.name, force)
  local words = {sotvsa, "scripts/wholebody/balance.lua", dir, tostring(seconds), string.format("%.3f", force)}
  for _, o in ipairs(stage.options) do words[#words + 1] = o end
  words[#words + 1] = "contact_check"
  os_util.mkdir(dir)
  local ok, how = os_util.run(words, " > " .. os_util.quote(dir .. "/log.txt") .. " 2>&1")
  local _, m = metrics.read(dir .. "/balance.metrics.csv")
  local value = function(name) return m and m[name] and m[name].value end
  local r = {force = force, dir = dir, exit = ok and "ok" or how, held = ok and value("feet_held") == 1,
             min_r = value("min_sole_force_r"), min_l = value("min_sole_force_l"), lift_ms = value("corner_lift_ms"),
             slip_mm = value("max_slip_mm"), lip = m and {mass = value("lip_mass"), com_height = value("lip_com_height"),
                                                          edge_distance = value("lip_edge_distance")}}
  print(string.format("  %-16s %6.1f N: %s (least sole force %s N, a corner off %s ms, slip %s mm%s)", stage.name, force,
                      r.held and "held" or "lost", r.min_r and string.format("%.0f/%.0f", r.min_r, r.min_l) or "-",
                      r.lift_ms and string.format("%.0f", r.lift_ms) or "-",
                      r.slip_mm and string.format("%.2f", r.slip_mm) or "-", ok and "" or (", the run failed: " .. how)))
  return r
end

-- The LIP bound of the stance balance.lua starts from (the same in every run: the
-- settling does not depend on the stage), from a first run's figures.
local function lip_bound(lip)
  load_plugin("sot")
  local pendulum = new("CapturePointCom", "lip", {com_height = lip.com_height})
  return pendulum:push_bound(lip.mass, lip.edge_distance, duration)
end

local rows, summary = {}, {}
local bound, lip
for _, stage in ipairs(chosen) do
  print(stage.what .. ":")
  -- bracket: 0 N holds (checked), the LIP bound does not (checked; if it does, say so)
  local first = run(stage, 0)
  rows[#rows + 1] = {stage = stage.name, r = first}
  if not first.lip or not first.lip.mass then
    error("the 0 N run of " .. stage.name .. " wrote no figures: see " .. first.dir .. "/log.txt", 0)
  end
  if not bound then
    lip = first.lip
    bound = lip_bound(lip)
    print(string.format("  LIP bound: m %.2f kg, z %.4f m (omega %.3f 1/s), CoM %.4f m from the support's edge, " ..
                        "0.1 s push: %.1f N", lip.mass, lip.com_height, math.sqrt(9.81 / lip.com_height),
                        lip.edge_distance, bound))
  end
  local lo, hi, best = 0, bound, first.held and first or nil
  if not first.held then hi = 0 end
  local top = run(stage, bound)
  rows[#rows + 1] = {stage = stage.name, r = top}
  if top.held then lo, hi, best = bound, bound, top end
  while hi - lo > resolution do
    local mid = 0.5 * (lo + hi)
    local r = run(stage, mid)
    rows[#rows + 1] = {stage = stage.name, r = r}
    if r.held then
      lo, best = mid, r
    else
      hi = mid
    end
  end
  -- the boundary need not be sharp (a corner lifting for a few ms after an active-set
  -- switch decides it): probe above it, and name what still holds
  local above = {}
  if hi > lo then
    for _, factor in ipairs{1.1, 1.2, 1.35} do
      local r = run(stage, lo * factor)
      rows[#rows + 1] = {stage = stage.name, r = r}
      if r.held then above[#above + 1] = string.format("%.0f", r.force) end
    end
  end
  summary[#summary + 1] = {stage = stage, held = lo, lost = hi, best = best, above = above}
end

-- Every run, and the table.
local f = assert(io.open(out .. "/push_sweep.csv", "w"))
f:write("stage,force_N,held,exit,min_sole_force_r_N,min_sole_force_l_N,corner_lift_ms,max_slip_mm,dir\n")
for _, row in ipairs(rows) do
  local r = row.r
  f:write(string.format("%s,%.3f,%d,%s,%s,%s,%s,%s,%s\n", row.stage, r.force, r.held and 1 or 0, r.exit,
                        metrics.format(r.min_r), metrics.format(r.min_l), metrics.format(r.lift_ms),
                        metrics.format(r.slip_mm), r.dir))
end
f:close()
local lines = {
  string.format("LIP bound: %.1f N (m %.2f kg, CoM height %.4f m, CoM %.4f m from the support's edge, 0.1 s push)",
                bound, lip.mass, lip.com_height, lip.edge_distance),
  "",
  "| stage | largest push held | first lost | / LIP bound | at the largest held: least sole force r / l, corner off, slip | held above it (probes at 1.1, 1.2, 1.35 x) |",
  "|---|---|---|---|---|---|",
}
for _, s in ipairs(summary) do
  local b = s.best
  lines[#lines + 1] = string.format("| %s | %.0f N | %s | **%.0f %%** | %s | %s |", s.stage.what, s.held,
                                    s.lost > s.held and string.format("%.0f N", s.lost) or "-", 100 * s.held / bound,
                                    b and b.min_r and string.format("%.0f / %.0f N, %.0f ms, %.2f mm", b.min_r, b.min_l,
                                                                    b.lift_ms, b.slip_mm) or "-",
                                    #s.above > 0 and (table.concat(s.above, ", ") .. " N") or "none")
end
local md = table.concat(lines, "\n") .. "\n"
local g = assert(io.open(out .. "/push_sweep.md", "w"))
g:write(md)
g:close()
print(md)
print("wrote " .. out .. "/push_sweep.csv and push_sweep.md")
