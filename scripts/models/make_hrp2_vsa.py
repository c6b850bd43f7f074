#!/usr/bin/python3
"""Writes hrp2_vsa.urdf: the project's HRP-2-sized humanoid (see ../../../shared/docs/robot.md).

Run from anywhere: /usr/bin/python3 scripts/models/make_hrp2_vsa.py  (rewrites the URDF
beside this script). The URDF is committed; edit this script, not the URDF.

Where the numbers come from (tags used in the comments below and in the URDF):
  [pub]      published: structure and joint order (stack-of-tasks HRP-2 scripts), joint
             limits (sot-torque-control test data), half-sitting leg angles and waist
             height, total height 1.539 m and mass 58 kg (Kaneko et al., ICRA 2004), foot
             sole 0.105 m below the ankle; as quoted in robot.md.
  [derived]  computed from [pub] numbers: thigh 0.30, shank 0.30, ankle height 0.105
             reproduce the half-sitting waist height 0.648702 m; the head-top offset makes
             the standing height 1.539 m; the chest mass completes 58 kg.
  [assumed]  not public, chosen plausible: link masses (a 58 kg robot whose heavy parts,
             computers and batteries, are in the chest and waist), link sizes from HRP-2
             photographs' proportions, inertias of uniform boxes / cylinders of those
             sizes, hip spacing, chest, neck and shoulder offsets, sole size and contact
             corners, effort and velocity limits (sized for the 0.10 m jump of robot.md:
             ~950 N of ground reaction, and consistent with the actuator torque ranges of
             actuators.md: AwAS up to ~199 N m, MACCEPA up to ~139 N m, x1' <= 6 rad/s).
  [recalled] the arm part of the half-sitting posture (shoulder pitch 0.261799, roll
             -+0.17453, elbow -0.523599, hand 0.1) as used by the stack-of-tasks HRP-2
             scripts; not listed in robot.md.
"""

import math
import os

# ---------------------------------------------------------------------------------------
# Inertia helpers (uniform solids about their centre of mass).


def box(m, a, b, c):
    """Box of sides a (x), b (y), c (z)."""
    return (m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12)


def cylinder_z(m, r, length):
    """Cylinder along z, radius r."""
    side = m * (3 * r * r + length * length) / 12
    return (side, side, m * r * r / 2)


# ---------------------------------------------------------------------------------------
# Geometry [derived]/[assumed]; see the module docstring.

THIGH = 0.30          # [derived] hip pitch to knee
SHANK = 0.30          # [derived] knee to ankle
ANKLE_HEIGHT = 0.105  # [pub] ankle joint to sole
HIP_Y = 0.06          # [assumed] half the hip spacing
CHEST_FROM_WAIST = (0.032, 0.0, 0.3507)   # [assumed] chest joints in the waist frame
NECK_FROM_CHEST = (-0.007, 0.0, 0.2943)   # [assumed] neck joints in the chest frame
HEAD_TOP = 1.539 - (THIGH + SHANK + ANKLE_HEIGHT) - CHEST_FROM_WAIST[2] - NECK_FROM_CHEST[2]
SHOULDER_FROM_CHEST = (0.008, 0.25, 0.181)  # [assumed] (y mirrored for the right arm)
UPPER_ARM = 0.25      # [assumed] shoulder to elbow
FOREARM = 0.25        # [assumed] elbow to wrist
PALM = 0.12           # [assumed] wrist to palm (hand frame)
SOLE = (0.23, 0.136)  # [assumed] sole length, width
SOLE_FRONT = 0.13     # [assumed] ankle to sole toe edge (so the heel edge is 0.10 behind)

# Masses [assumed], kg; the chest takes what completes 58 kg [derived].
MASS = {
    "waist": 10.0,
    "hip_yaw": 0.6, "hip_roll": 1.0, "thigh": 3.4, "shank": 2.1, "ankle": 0.5, "foot": 1.0,
    "chest_yaw": 0.5, "neck": 0.3, "head": 2.2,
    "shoulder_pitch": 0.5, "shoulder_roll": 0.6, "upper_arm": 1.3, "forearm": 1.0,
    "wrist_yaw": 0.5, "hand": 0.7, "finger": 0.2,
}
LEG = ["hip_yaw", "hip_roll", "thigh", "shank", "ankle", "foot"]
ARM = ["shoulder_pitch", "shoulder_roll", "upper_arm", "forearm", "wrist_yaw", "hand", "finger"]
TOTAL = 58.0  # [pub]
MASS["chest"] = TOTAL - (MASS["waist"] + 2 * sum(MASS[k] for k in LEG) + MASS["chest_yaw"]
                         + MASS["neck"] + MASS["head"] + 2 * sum(MASS[k] for k in ARM))

# Limits, rad [pub] (right side; the left mirrors roll and yaw).
LIMITS = {
    "hip_yaw": (-0.785, 0.524), "hip_roll": (-0.611, 0.349), "hip_pitch": (-2.182, 0.733),
    "knee": (-0.035, 2.618), "ankle_pitch": (-1.309, 0.733), "ankle_roll": (-0.349, 0.611),
    "chest_yaw": (-0.785, 0.785), "chest_pitch": (-0.087, 1.047),
    "head_yaw": (-0.785, 0.785), "head_pitch": (-0.524, 0.785),
    "shoulder_pitch": (-3.142, 1.047), "shoulder_roll": (-1.658, 0.175),
    "shoulder_yaw": (-1.606, 1.606), "elbow": (-2.391, 0.035),
    "wrist_yaw": (-1.606, 1.606), "wrist_pitch": (-1.606, 1.606), "hand": (-1.0, 1.0),
}
MIRRORED = {"hip_yaw", "hip_roll", "ankle_roll", "shoulder_roll", "shoulder_yaw", "wrist_yaw"}

# Effort limits, N m [assumed], velocity limits rad/s [assumed].
EFFORT = {
    "hip_yaw": 60, "hip_roll": 150, "hip_pitch": 199, "knee": 139, "ankle_pitch": 139,
    "ankle_roll": 100, "chest_yaw": 100, "chest_pitch": 150, "head_yaw": 10, "head_pitch": 10,
    "shoulder_pitch": 60, "shoulder_roll": 60, "shoulder_yaw": 40, "elbow": 40,
    "wrist_yaw": 20, "wrist_pitch": 20, "hand": 5,
}
VELOCITY = 6.0

# Half-sitting [pub] legs, [recalled] arms.
HALF_SITTING = {
    "hip_pitch": -0.453786, "knee": 0.872665, "ankle_pitch": -0.418879,
    "shoulder_pitch": 0.261799, "shoulder_roll": -0.17453, "elbow": -0.523599, "hand": 0.1,
}
WAIST_HEIGHT = 0.648702  # [pub]

out = []


def fmt(v):
    return " ".join("%.9g" % x for x in v)


def link(name, mass=None, com=(0, 0, 0), inertia=None, note=""):
    if mass is None:
        out.append('  <link name="%s"/>%s' % (name, ("  <!-- %s -->" % note) if note else ""))
        return
    ixx, iyy, izz = inertia
    out.append('  <link name="%s">%s' % (name, ("  <!-- %s -->" % note) if note else ""))
    out.append('    <inertial>')
    out.append('      <mass value="%.9g"/>' % mass)
    out.append('      <origin xyz="%s" rpy="0 0 0"/>' % fmt(com))
    out.append('      <inertia ixx="%.9g" ixy="0" ixz="0" iyy="%.9g" iyz="0" izz="%.9g"/>'
               % (ixx, iyy, izz))
    out.append('    </inertial>')
    out.append('  </link>')


AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}


def joint(name, parent, child, xyz, axis=None, kind=None, note=""):
    if axis is None:
        out.append('  <joint name="%s" type="fixed">%s' % (name, ("  <!-- %s -->" % note) if note else ""))
    else:
        out.append('  <joint name="%s" type="revolute">%s' % (name, ("  <!-- %s -->" % note) if note else ""))
    out.append('    <parent link="%s"/>' % parent)
    out.append('    <child link="%s"/>' % child)
    out.append('    <origin xyz="%s" rpy="0 0 0"/>' % fmt(xyz))
    if axis is not None:
        side, base = kind
        lo, hi = LIMITS[base]
        if side == "l" and base in MIRRORED:
            lo, hi = -hi, -lo
        out.append('    <axis xyz="%s"/>' % fmt(AXES[axis]))
        out.append('    <limit lower="%.6g" upper="%.6g" effort="%g" velocity="%g"/>'
                   % (lo, hi, EFFORT[base], VELOCITY))
    out.append('  </joint>')


def leg(s):
    sign = -1 if s == "r" else 1
    p = s + "_"
    out.append("  <!-- %s leg: hip yaw (z), roll (x), pitch (y), knee (y), ankle pitch (y), "
               "roll (x) [pub]; lengths [derived]; masses, sizes [assumed] -->"
               % ("right" if s == "r" else "left"))
    joint(p + "hip_yaw", "waist", p + "hip_yaw_link", (0, sign * HIP_Y, 0), "z", (s, "hip_yaw"))
    link(p + "hip_yaw_link", MASS["hip_yaw"], (0, 0, 0), cylinder_z(MASS["hip_yaw"], 0.05, 0.06))
    joint(p + "hip_roll", p + "hip_yaw_link", p + "hip_roll_link", (0, 0, 0), "x", (s, "hip_roll"))
    link(p + "hip_roll_link", MASS["hip_roll"], (0, 0, 0), box(MASS["hip_roll"], 0.1, 0.1, 0.1))
    joint(p + "hip_pitch", p + "hip_roll_link", p + "thigh", (0, 0, 0), "y", (s, "hip_pitch"))
    link(p + "thigh", MASS["thigh"], (0, 0, -THIGH / 2), cylinder_z(MASS["thigh"], 0.06, THIGH))
    joint(p + "knee", p + "thigh", p + "shank", (0, 0, -THIGH), "y", (s, "knee"))
    link(p + "shank", MASS["shank"], (0, 0, -SHANK / 2), cylinder_z(MASS["shank"], 0.05, SHANK))
    joint(p + "ankle_pitch", p + "shank", p + "ankle_link", (0, 0, -SHANK), "y", (s, "ankle_pitch"))
    link(p + "ankle_link", MASS["ankle"], (0, 0, 0), box(MASS["ankle"], 0.08, 0.08, 0.08))
    joint(p + "ankle_roll", p + "ankle_link", p + "foot", (0, 0, 0), "x", (s, "ankle_roll"))
    foot_com = (SOLE_FRONT - SOLE[0] / 2, 0, -ANKLE_HEIGHT + 0.02)
    link(p + "foot", MASS["foot"], foot_com, box(MASS["foot"], SOLE[0], SOLE[1], 0.04))
    # Sole frame: at the ground contact surface, axes as the foot's [pub: 0.105 m].
    joint(p + "sole_joint", p + "foot", p + "sole", (0, 0, -ANKLE_HEIGHT),
          note="sole 0.105 m below the ankle [pub]")
    link(p + "sole")
    back = SOLE_FRONT - SOLE[0]
    for name, x, y in (("front_left", SOLE_FRONT, SOLE[1] / 2),
                       ("front_right", SOLE_FRONT, -SOLE[1] / 2),
                       ("back_left", back, SOLE[1] / 2), ("back_right", back, -SOLE[1] / 2)):
        joint("%ssole_%s_joint" % (p, name), p + "sole", "%ssole_%s" % (p, name), (x, y, 0),
              note="contact point: sole corner [assumed sole %.3g x %.3g m]" % SOLE)
        link("%ssole_%s" % (p, name))


def arm(s):
    sign = -1 if s == "r" else 1
    p = s + "_"
    out.append("  <!-- %s arm: shoulder pitch (y), roll (x), yaw (z), elbow (y), wrist yaw "
               "(z), wrist pitch (y), hand (x) [pub]; lengths, masses, sizes [assumed] -->"
               % ("right" if s == "r" else "left"))
    x, y, z = SHOULDER_FROM_CHEST
    joint(p + "shoulder_pitch", "chest", p + "shoulder_pitch_link", (x, sign * y, z), "y",
          (s, "shoulder_pitch"))
    link(p + "shoulder_pitch_link", MASS["shoulder_pitch"], (0, 0, 0),
         box(MASS["shoulder_pitch"], 0.08, 0.08, 0.08))
    joint(p + "shoulder_roll", p + "shoulder_pitch_link", p + "shoulder_roll_link", (0, 0, 0),
          "x", (s, "shoulder_roll"))
    link(p + "shoulder_roll_link", MASS["shoulder_roll"], (0, 0, 0),
         box(MASS["shoulder_roll"], 0.08, 0.08, 0.08))
    joint(p + "shoulder_yaw", p + "shoulder_roll_link", p + "upper_arm", (0, 0, 0), "z",
          (s, "shoulder_yaw"))
    link(p + "upper_arm", MASS["upper_arm"], (0, 0, -UPPER_ARM / 2),
         cylinder_z(MASS["upper_arm"], 0.045, UPPER_ARM))
    joint(p + "elbow", p + "upper_arm", p + "forearm", (0, 0, -UPPER_ARM), "y", (s, "elbow"))
    link(p + "forearm", MASS["forearm"], (0, 0, -FOREARM / 2),
         cylinder_z(MASS["forearm"], 0.04, FOREARM))
    joint(p + "wrist_yaw", p + "forearm", p + "wrist_yaw_link", (0, 0, -FOREARM), "z",
          (s, "wrist_yaw"))
    link(p + "wrist_yaw_link", MASS["wrist_yaw"], (0, 0, 0),
         box(MASS["wrist_yaw"], 0.06, 0.06, 0.06))
    joint(p + "wrist_pitch", p + "wrist_yaw_link", p + "wrist", (0, 0, 0), "y",
          (s, "wrist_pitch"))
    link(p + "wrist", MASS["hand"], (0, 0, -PALM / 2), box(MASS["hand"], 0.05, 0.09, PALM))
    joint(p + "hand", p + "wrist", p + "finger", (0, sign * 0.03, -PALM / 2), "x", (s, "hand"),
          note="the gripper")
    link(p + "finger", MASS["finger"], (0, 0, -0.04), box(MASS["finger"], 0.02, 0.02, 0.08))
    joint(p + "hand_frame_joint", p + "wrist", p + "hand_frame", (0, 0, -PALM),
          note="operational hand frame at the palm [assumed]")
    link(p + "hand_frame")


out.append('<?xml version="1.0"?>')
out.append("<!-- Generated by scripts/models/make_hrp2_vsa.py; edit that script, not this file.")
out.append("     An HRP-2-sized humanoid for sot-vsa: free flyer + 30 revolute joints.")
out.append("     Sources of the numbers: see the script's docstring ([pub], [derived], "
           "[assumed], [recalled]).")
out.append("     Total mass %.6g kg, standing height 1.539 m. -->" % TOTAL)
out.append('<robot name="hrp2_vsa">')
out.append("  <!-- waist: the free-flyer root; heavy (batteries) [assumed] -->")
link("waist", MASS["waist"], (0, 0, 0.05), box(MASS["waist"], 0.20, 0.26, 0.16))
leg("r")
leg("l")
out.append("  <!-- chest yaw (z), pitch (y) [pub]; chest carries the computers and batteries; "
           "its mass completes 58 kg [derived] -->")
joint("chest_yaw", "waist", "chest_yaw_link", CHEST_FROM_WAIST, "z", ("c", "chest_yaw"))
link("chest_yaw_link", MASS["chest_yaw"], (0, 0, 0), box(MASS["chest_yaw"], 0.08, 0.08, 0.08))
joint("chest_pitch", "chest_yaw_link", "chest", (0, 0, 0), "y", ("c", "chest_pitch"))
link("chest", MASS["chest"], (-0.02, 0, 0.15), box(MASS["chest"], 0.25, 0.32, 0.35),
     note="%.6g kg [derived]" % MASS["chest"])
out.append("  <!-- head yaw (z), pitch (y) [pub]; top of the head at 1.539 m standing [derived] -->")
joint("head_yaw", "chest", "neck", NECK_FROM_CHEST, "z", ("c", "head_yaw"))
link("neck", MASS["neck"], (0, 0, 0), box(MASS["neck"], 0.05, 0.05, 0.05))
joint("head_pitch", "neck", "head", (0, 0, 0), "y", ("c", "head_pitch"))
link("head", MASS["head"], (0.02, 0, HEAD_TOP / 2), box(MASS["head"], 0.20, 0.18, HEAD_TOP))
joint("head_top_joint", "head", "head_top", (0, 0, HEAD_TOP), note="top of the head [derived]")
link("head_top")
arm("r")
arm("l")
out.append("  <!-- Postures (a sot-vsa extension, ignored by other URDF readers): joint "
           "angles in rad, root = free-flyer position (x y z) with identity orientation. -->")
out.append('  <sotvsa_posture name="half_sitting" root_xyz="0 0 %.6f">' % WAIST_HEIGHT)
for s in ("r", "l"):
    for base in ("hip_pitch", "knee", "ankle_pitch"):
        out.append('    <joint name="%s_%s" value="%.6f"/>  <!-- [pub] -->'
                   % (s, base, HALF_SITTING[base]))
for s in ("r", "l"):
    for base in ("shoulder_pitch", "shoulder_roll", "elbow", "hand"):
        v = HALF_SITTING[base]
        if s == "l" and base == "shoulder_roll":
            v = -v
        out.append('    <joint name="%s_%s" value="%.6f"/>  <!-- [recalled] -->' % (s, base, v))
out.append("  </sotvsa_posture>")
out.append("</robot>")

here = os.path.dirname(os.path.abspath(__file__))
with open(os.path.join(here, "hrp2_vsa.urdf"), "w") as f:
    f.write("\n".join(out) + "\n")
print("wrote hrp2_vsa.urdf: chest %.3f kg, head top %.4f m" % (MASS["chest"], HEAD_TOP))
