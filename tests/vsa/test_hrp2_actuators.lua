-- scripts/wholebody/hrp2.lua's actuators: hrp2.stiffness_range is the stiffness the C++
-- models give (VsaSimulator, the same model classes the MPCs and the plant use) at the x2
-- bounds of their barriers' free zones; hrp2.stiffness_lead is travel / rate + rate / accel
-- on hand-computed cases; the tables set through model_parameter are the plant's and the
-- MPC's. Run from the source root. Fails with what differs.
dt(1e-4)
local hrp2 = dofile("scripts/wholebody/hrp2.lua")
hrp2.load_plugins()
local function near(what, got, want, tol)
  if not (math.abs(got - want) <= tol) then
    error(string.format("%s: %.12g, expected %.12g (tolerance %g)", what, got, want, tol), 2)
  end
end

-- 1. The range against the C++ model at zero deflection, inside the barrier's free zone.
local k_min, k_max = hrp2.stiffness_range()
local checked = {}
for a, name in ipairs(hrp2.joints) do
  local act = hrp2.actuator(name)
  if not checked[act.model] then
    checked[act.model] = true
    local sim = new("VsaSimulator", "sim_" .. act.model, {model = act.model})
    for k, v in pairs(act.parameters) do sim:model_parameter(k, v) end
    local p = act.parameters
    local m = hrp2.barrier_margin * (p.x2_max - p.x2_min)
    for _, case in ipairs{{p.x2_min + m, k_min[a], "K_min"}, {p.x2_max - m, k_max[a], "K_max"}} do
      sim.x1, sim.x2 = 0.0, case[1]
      sim:reset()
      near(name .. " " .. case[3] .. " against the " .. act.model .. " model", case[2], sim.K(now())[1], 1e-9 * case[2])
    end
  end
end
-- the hand-computed values: AwAS 2 k r^2 at r = 0.024, 0.096; MACCEPA k B C P / (C - B) at P = 0.01, 0.19
local knee, hip = hrp2.joint_index("r_knee"), hrp2.joint_index("r_hip_pitch")
near("AwAS K_min", k_min[hip], 2 * 1e5 * 0.024 ^ 2, 1e-9)
near("AwAS K_max", k_max[hip], 2 * 1e5 * 0.096 ^ 2, 1e-9)
near("MACCEPA K_min", k_min[knee], 2e4 * 0.08 * 0.25 * 0.01 / 0.17, 1e-9)
near("MACCEPA K_max", k_max[knee], 2e4 * 0.08 * 0.25 * 0.19 / 0.17, 1e-9)
-- margin 0: the mechanical range
local m0_min, m0_max = hrp2.stiffness_range(0)
near("AwAS mechanical K_max", m0_max[hip], 2000, 1e-9)
near("MACCEPA mechanical K_min", m0_min[knee], 0, 1e-12)

-- 2. The lead: AwAS 720 -> 1843.2 N m/rad is r 0.06 -> 0.096 m at 0.4 m/s, 40 m/s^2:
-- 0.036 / 0.4 + 0.4 / 40 = 0.1 s; MACCEPA 235.29 -> 50 N m/rad lowers P from 0.1 to 0.02125 m
-- at 0.7 m/s, 20 m/s^2: 0.07875 / 0.7 + 0.035 = 0.1475 s; raising it back at 0.1 m/s:
-- 0.07875 / 0.1 + 0.005 = 0.7925 s; a short move (1 mm at AwAS: never reaches 0.4 m/s, the
-- triangle 2 sqrt(d / a)).
local t, d = hrp2.stiffness_lead("r_hip_pitch", 720, 1843.2)
near("AwAS lead", t, 0.036 / 0.4 + 0.4 / 40, 1e-12)
near("AwAS travel", d, 0.036, 1e-12)
local k_mid = 2e4 * 0.08 * 0.25 * 0.1 / 0.17
local p_low = 50 * 0.17 / (2e4 * 0.08 * 0.25)
near("MACCEPA lead down at the knees' 0.7 m/s (the model's)", hrp2.stiffness_lead("r_knee", k_mid, 50),
     (0.1 - p_low) / 0.7 + 0.7 / 20, 1e-12)
local knee_down = hrp2.actuator_sizes.MACCEPA.x2_rate_down_max
hrp2.actuator_sizes.MACCEPA.x2_rate_down_max = 0.1  -- jump.lua knee_down_rate=0.1 (session 13's)
near("MACCEPA lead down at 0.1 m/s", hrp2.stiffness_lead("r_knee", k_mid, 50), (0.1 - p_low) / 0.1 + 0.1 / 20, 1e-12)
hrp2.actuator_sizes.MACCEPA.x2_rate_down_max = knee_down
near("MACCEPA lead up", hrp2.stiffness_lead("r_knee", 50, k_mid), (0.1 - p_low) / 0.1 + 0.1 / 20, 1e-12)
local r1 = math.sqrt(720 / 2e5) + 1e-3
near("AwAS short lead", hrp2.stiffness_lead("r_hip_pitch", 720, 2e5 * r1 * r1), 2 * math.sqrt(1e-3 / 40), 1e-12)

-- 3. Every entry of the tables is a parameter the plant and the MPCs accept (an unknown
-- name or an inconsistent value throws, naming it).
local vsa = new("VsaActuatorArray", "vsa_check", {models = hrp2.actuator_models()})
local bank = new("VsaMpcBank", "bank_check", {models = hrp2.actuator_models()})
for _, e in ipairs{vsa, bank} do hrp2.set_actuator_parameters(e) end
print(string.format("hrp2 actuators: AwAS K %.1f-%.1f, MACCEPA K %.1f-%.1f N m/rad inside the barrier; leads " ..
                    "AwAS %.3f s, MACCEPA (the knees' rates) down %.4f s, up %.4f s: ok", k_min[hip], k_max[hip], k_min[knee], k_max[knee],
                    t, hrp2.stiffness_lead("r_knee", k_mid, 50), hrp2.stiffness_lead("r_knee", 50, k_mid)))
