"""Franka Emika Panda: kinematics, limits and masses.

Kinematics and limits: Franka's published modified DH parameters and joint
limits (FACTS.md). Link masses: the identified dynamic parameters of Gaz et
al., "Dynamic Identification of the Franka Emika Panda Robot" (RA-L 2019).
"""

import math

NUM_JOINTS = 7

# Modified (Craig) DH rows (a_{i-1}, d_i, alpha_{i-1}) for joints 1..7.
DH = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
)
FLANGE_D = 0.107  # flange offset along joint 7's axis

# Side-mount bracket: the hand hangs below the flange with its palm facing
# sideways (the paper's lateral grasp), so that the arm works in its usual
# flange-down posture and the hand's yaw is joint 7. In the link-7 frame the
# hand origin (back of the hand base) sits 4 cm behind the flange axis and
# 6 cm below the flange; hand z (palm normal) = link-7 x, hand y (up) = -z.
BRACKET_OFFSET = (-0.04, 0.0, FLANGE_D + 0.06)
BRACKET_ROTATION = ((0.0, 0.0, 1.0), (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0))  # columns: hand x, y, z
# The bracket plate between flange and hand top (link-7 frame), 0.1 kg aluminium.
BRACKET_BOX = ((-0.02, 0.0, FLANGE_D + 0.0125), (0.03, 0.03, 0.0125))
BRACKET_MASS = 0.1

JOINT_LIMITS = (
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
)
# Maximum joint speeds, rad/s (Franka datasheet).
JOINT_SPEED_LIMITS = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)
# Maximum joint torques, N m (Franka datasheet).
JOINT_TORQUE_LIMITS = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)

# Link masses, kg (Gaz et al. 2019); link 0 is the fixed base.
LINK_MASSES = (4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522)

# Link collision capsules in each link's own frame: (from, to, radius). Sized
# after the Panda's outer shell (about 12 cm across the shoulder and elbow,
# 9 cm at the wrist); neighbouring capsules meet at the joints, where the
# parent-child filter of MuJoCo keeps them from colliding.
LINK_CAPSULES = (
    ((0.0, 0.0, -0.19), (0.0, 0.0, -0.06), 0.06),
    ((0.0, 0.0, 0.0), (0.0, -0.20, 0.0), 0.06),
    ((0.0, 0.0, -0.12), (0.0, 0.0, -0.02), 0.055),
    ((0.0, 0.0, 0.0), (-0.07, 0.22, 0.0), 0.055),
    ((0.0, 0.0, -0.26), (0.0, 0.0, -0.10), 0.045),
    ((0.0, 0.0, 0.0), (0.088, 0.0, 0.0), 0.045),
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.06), 0.04),
)
BASE_CAPSULE = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.14), 0.07)

# Joint PD, tuned for < 5 mm hand tracking at 1 m/s with 2 ms steps: kp gives
# a closed-loop bandwidth of roughly 10-20 Hz on the link inertias, kv makes
# it close to critically damped. Velocity feed-forward runs through kv.
JOINT_KP = (4500.0, 4500.0, 3500.0, 3500.0, 800.0, 800.0, 400.0)
JOINT_KV = (450.0, 450.0, 350.0, 350.0, 40.0, 40.0, 20.0)
# Reflected rotor inertia (kg m^2) and viscous friction (N m s/rad): values of
# the order of the identified Panda parameters; the armature also keeps the
# light wrist links stable at 2 ms.
JOINT_ARMATURE = (0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05)
JOINT_DAMPING = (1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5)
