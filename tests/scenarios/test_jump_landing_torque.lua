-- The landing's torque bound (issue 16 item 2, jump.lua landing_torque=1), checked against
-- closed forms, without running a jump:
--   1. hrp2.deflection_limit: the free zone the MPC's barrier leaves, x1_max - 5 % of the
--      range (AwAS 0.25 - 0.025 = 0.225 rad, MACCEPA 0.6 - 0.06 = 0.54 rad);
--   2. hrp2.spring_deflection against the inverse maps: AwAS phi = asin(tau / (k r^2)) / 2
--      with K0 = 2 k r^2; MACCEPA its torque map at the deflection returned equals tau;
--   3. the linear bound K0 = |tau| / delta_max (the compliance stage's): the MACCEPA spring
--      then carries |tau| within delta_max up to K0 = c / (d - s) (~252 N m/rad, 136 N m: its
--      torque at the limit is affine in K0), not beyond; the AwAS spring never does
--      (sin(2 delta) / 2 < delta: it needs asin(2 delta) / 2, 3.7 % beyond 0.225 rad);
--   4. hrp2.landing_torque: n |tau_stand| element by element, the knees' lever folded (closed form);
--   5. hrp2.torque_bound, the exact bound K0 = (|tau| - c) / s (the compliance stage's with
--      actuators): on both models, random |tau|, the spring at it carries |tau| at exactly
--      delta_max (hrp2.spring_deflection, the models' torque maps inverted by bisection).
-- Run by ctest as: sotvsa tests/scenarios/test_jump_landing_torque.lua
local hrp2 = dofile("scripts/wholebody/hrp2.lua")
local passed, failures = 0, 0
local function check(ok, text)
  print((ok and "ok   " or "FAIL ") .. text)
  if ok then passed = passed + 1 else failures = failures + 1 end
end
local function near(a, b, tol) return math.abs(a - b) <= tol end

-- 1. the deflection limits
local awas, maccepa = "r_hip_pitch", "r_knee"
check(near(hrp2.deflection_limit(awas), 0.225, 1e-15), string.format("AwAS deflection limit %.6f rad (0.225)",
                                                                     hrp2.deflection_limit(awas)))
check(near(hrp2.deflection_limit(maccepa), 0.54, 1e-15), string.format("MACCEPA deflection limit %.6f rad (0.54)",
                                                                       hrp2.deflection_limit(maccepa)))

-- 2. the deflection carrying a torque against the inverse maps
local pa = hrp2.actuator(awas).parameters
for _, c in ipairs{{K0 = 300, tau = 20}, {K0 = 1843, tau = 150}, {K0 = 115, tau = 9.7}} do
  local r2 = c.K0 / (2 * pa.k)
  local closed = math.asin(c.tau / (pa.k * r2)) / 2
  local got = hrp2.spring_deflection(awas, c.K0, c.tau)
  check(near(got, closed, 1e-12), string.format("AwAS K0 %.0f, tau %.1f: deflection %.9f rad, closed form %.9f",
                                                c.K0, c.tau, got, closed))
end
local pm = hrp2.actuator(maccepa).parameters
local function maccepa_torque(a, K0)
  local P = K0 * (pm.C - pm.B) / (pm.k * pm.B * pm.C)
  local L = math.sqrt(pm.B ^ 2 + pm.C ^ 2 - 2 * pm.B * pm.C * math.cos(a))
  return pm.k * pm.B * pm.C * math.sin(a) * (1 + (P - (pm.C - pm.B)) / L)
end
for _, c in ipairs{{K0 = 114, tau = 61.5}, {K0 = 235, tau = 75}, {K0 = 30, tau = 10}} do
  local a = hrp2.spring_deflection(maccepa, c.K0, c.tau)
  check(near(maccepa_torque(a, c.K0), c.tau, 1e-9 * c.tau),
        string.format("MACCEPA K0 %.0f: carries %.1f N m at %.6f rad (map %.9f)", c.K0, c.tau, a, maccepa_torque(a, c.K0)))
end
check(hrp2.spring_deflection(maccepa, 30, 500) == math.huge, "MACCEPA K0 30 cannot carry 500 N m within x1_max: inf")

-- 3. the linear bound K0 = |tau| / delta_max, spring by spring. MACCEPA's torque at the
-- limit d is affine in K0: tau(d, K0) = c + s K0, s = (C - B) sin d / L(d), c = k B C sin d
-- (1 - (C - B) / L(d)); the linear bound holds (tau(d, K0) >= K0 d) while K0 <= c / (d - s).
do
  local d = hrp2.deflection_limit(maccepa)
  local L = math.sqrt(pm.B ^ 2 + pm.C ^ 2 - 2 * pm.B * pm.C * math.cos(d))
  local s_ = (pm.C - pm.B) * math.sin(d) / L
  local c_ = pm.k * pm.B * pm.C * math.sin(d) * (1 - (pm.C - pm.B) / L)
  local K_cross = c_ / (d - s_)
  check(near(maccepa_torque(d, K_cross), K_cross * d, 1e-9 * K_cross), string.format(
        "MACCEPA: the linear bound holds up to K0 = %.1f N m/rad (|tau| <= %.1f N m)", K_cross, K_cross * d))
  for _, tau in ipairs{20, 61.5, 88, 0.999 * K_cross * d} do
    local a = hrp2.spring_deflection(maccepa, tau / d, tau)
    check(a <= d, string.format("MACCEPA at K0 = %.1f / %.2f = %.1f carries %.1f N m at %.4f rad <= %.2f", tau, d, tau / d,
                                tau, a, d))
  end
  local tau = 1.01 * K_cross * d
  local a = hrp2.spring_deflection(maccepa, tau / d, tau)
  check(a > d, string.format("MACCEPA beyond it (%.1f N m): %.4f rad > %.2f, the linear bound too soft", tau, a, d))
end
do
  local d, tau = hrp2.deflection_limit(awas), 20
  local a = hrp2.spring_deflection(awas, tau / d, tau)
  local closed = math.asin(2 * d) / 2
  check(near(a, closed, 1e-12) and a > d, string.format("AwAS at K0 = tau / %.3f needs %.4f rad = asin(2 d) / 2 > %.3f " ..
                                                         "(the linear bound is %.1f %% short on AwAS)", d, a, d,
                                                         100 * (a / d - 1)))
end

-- 4. the prediction: n |tau_stand| on every joint, the knees times their folded lever. For
-- a thigh equal to the shank (a) the hip-ankle line is h = 2 a cos(q / 2) and the knee's
-- lever a sin(q / 2): folded by `drop`, q' = 2 acos((h - drop) / (2 a)), the factor
-- sin(q' / 2) / sin(q / 2) (another form than hrp2's sin q / h).
do
  local stand, q = {}, {}
  for a = 1, #hrp2.joints do stand[a], q[a] = (a % 2 == 0 and -1 or 1) * 0.5 * a, 0.8727 end
  local drop, n = 0.0997, 2.0
  local lt = hrp2.landing_torque(stand, q, n, drop)
  local a_ = hrp2.leg.thigh
  local q_folded = 2 * math.acos((2 * a_ * math.cos(0.8727 / 2) - drop) / (2 * a_))
  local factor = math.sin(q_folded / 2) / math.sin(0.8727 / 2)
  local ok, worst = lt.n == n, 0
  for j, name in ipairs(hrp2.joints) do
    local expected = n * math.abs(stand[j]) * (name:find("knee") and factor or 1)
    worst = math.max(worst, math.abs(lt.tau[j] - expected) / expected)
  end
  check(ok and worst < 1e-12 and math.abs(lt.knee_factor - factor) < 1e-12 and math.abs(lt.knee_q - q_folded) < 1e-12,
        string.format("landing_torque: n |tau_stand|, the knees x%.6f (closed form %.6f, q' %.4f rad); worst %.1e",
                      lt.knee_factor, factor, q_folded, worst))
  check(not pcall(hrp2.landing_torque, stand, q, n, 0.7), "a drop that folds the knee beyond its range is refused")
end

-- 5. the exact bound against the torque maps: at K0 = hrp2.torque_bound(name, tau) the
-- spring's deflection carrying tau is delta_max, for random torques the range can carry
do
  math.randomseed(16)
  for _, name in ipairs{awas, maccepa} do
    local d = hrp2.deflection_limit(name)
    local _, c, s_ = hrp2.torque_bound(name, 1)
    local act = hrp2.actuator(name)
    local K_hi = hrp2.stiffness_at_x2(act, act.parameters.x2_max)
    local worst, n = 0, 0
    for _ = 1, 50 do
      local tau = (c + s_ * K_hi * (0.02 + 0.98 * math.random())) * (math.random() < 0.5 and -1 or 1)
      local K0 = hrp2.torque_bound(name, tau)
      worst, n = math.max(worst, math.abs(hrp2.spring_deflection(name, K0, tau) - d) / d), n + 1
    end
    check(worst < 1e-9, string.format("%s: at the exact bound the spring carries |tau| at %.3f rad to %.1e " ..
                                      "(%d random torques; c %.3f N m, s %.6f)", name, d, worst, n, c, s_))
  end
  check(hrp2.torque_bound(maccepa, 10) == 0, "MACCEPA: a torque within its offset bounds nothing")
end

print(string.format("%d passed, %d failed", passed, failures))
if failures > 0 then error(failures .. " checks failed") end
