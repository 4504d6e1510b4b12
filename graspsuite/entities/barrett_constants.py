"""Dimensions, limits and masses of the Barrett Hand BH8-28x model.

Sources: Barrett's published kinematics (BH8-280/282 manual, DH table) as
collected in ``shared/FACTS.md``. Each number carries a one-line source or
justification; tests in ``tests/test_barrett_hand.py`` check their effect.

Hand frame (the ``hand_base`` body): the origin is the flange attachment point,
+z is the palm normal (the approach direction), +x points from finger F3 to
fingers F1/F2 (the closing plane is x-z), +y = z cross x.
"""

import math

# --- Kinematics -------------------------------------------------------------
# Palm surface height above the hand base (Barrett: "palm about 80 mm above base").
PALM_Z = 0.080
# Palm half extents in x and y (Barrett: palm about 90 mm across; 70 mm tall so
# the palm clears the ground when the palm centre is 45 mm above it).
PALM_HALF_X = 0.045
PALM_HALF_Y = 0.035
# Thickness of the compliant inner palm pad that carries the palm force sensor.
PALM_PAD_THICKNESS = 0.005
# Spread axes of F1/F2 sit 25 mm either side of the palm centre (Barrett Aw).
SPREAD_AXIS_OFFSET = 0.025
# Knuckle link: spread axis to proximal joint, 50 mm (Barrett A1).
KNUCKLE_LENGTH = 0.050
# Proximal joints sit 10 mm above the palm surface (half a finger thickness),
# so that an open finger lies flat just above the palm plane.
FINGER_JOINT_HEIGHT = PALM_Z + 0.010
# Proximal link 70 mm (Barrett A2), distal link 50 mm (Barrett A3).
PROXIMAL_LENGTH = 0.070
DISTAL_LENGTH = 0.050
# Built-in bend of the distal link towards the palm side (Barrett phi3 = 42 deg).
DISTAL_BEND = math.radians(42.0)
# Finger cross-section: 20 mm wide (y) and 20 mm thick (z), Barrett finger size.
FINGER_HALF_WIDTH = 0.010
FINGER_HALF_THICKNESS = 0.010
# Thickness of the inner (palm-side) pad of each finger link, the sensing zone.
FINGER_PAD_THICKNESS = 0.004
# Fingertip lateral offset of the contact point (Barrett: 9.5 mm).
FINGERTIP_OFFSET = 0.0095
# Knuckle housing radius around each proximal joint (outer contact zone).
KNUCKLE_RADIUS = 0.010

# Default spread of F1/F2 (0 = both point the same way, opposing F3).
DEFAULT_SPREAD = 0.0

# --- Joint limits -----------------------------------------------------------
# Proximal 0..140 deg (Barrett J2: 0 = finger straight out in the palm plane).
PROXIMAL_RANGE = (0.0, 2.44)
# Distal 0..48 deg (Barrett J3).
DISTAL_RANGE = (0.0, 0.84)
# Distal follows 1/3 of the proximal angle (motor ratios 125:1 and 93.75:1 and
# the finger's cable drive give the 1:3 coupling of Barrett's manual).
DISTAL_COUPLING = 1.0 / 3.0

# --- Actuation --------------------------------------------------------------
# Finger base torque bound of the seed paper (Table III): 2 N m; negative opens.
MAX_FINGER_TORQUE = 2.0
# Viscous damping of each finger joint: 0.05 N m s/rad, the order of a geared
# DC motor's back-EMF damping reflected through a 125:1 drive.
FINGER_DAMPING = 0.05
# Reflected rotor inertia of each finger joint (keeps the light links stable
# at 2 ms steps); 1e-3 kg m^2 ~ a 3e-8 kg m^2 rotor through 125:1 plus gears.
FINGER_ARMATURE = 1e-3
# Joint end stops: MuJoCo's default limit (time constant 20 ms) lets 2 N m push
# a light finger 0.03 rad past its stop; a 5 ms constant (2.5 physics steps,
# the stiffest MuJoCo keeps stable) models the rigid mechanical stop.
LIMIT_SOLREF = (0.005, 1.0)
# The same stiffness for the distal coupling: a cable drive, not a spring.
COUPLING_SOLREF = (0.005, 1.0)
# Breakaway (TorqueSwitch): when the proximal link is blocked, the distal keeps
# closing. The clutch slips when the proximal stalls (speed below this) while
# the command closes with at least this fraction of the maximum torque.
BREAKAWAY_STALL_SPEED = 0.05  # rad/s
BREAKAWAY_TORQUE_FRACTION = 0.5

# --- Masses (Barrett BH8-282 datasheet, as in FACTS.md) ---------------------
HAND_BASE_MASS = 0.388
KNUCKLE_MASS = 0.141
PROXIMAL_MASS = 0.062
DISTAL_MASS = 0.042
# F1 and F2 carry a knuckle each; F3's knuckle is part of the hand base.
TOTAL_MASS = HAND_BASE_MASS + 2 * KNUCKLE_MASS + 3 * (PROXIMAL_MASS + DISTAL_MASS)

# --- Contact ----------------------------------------------------------------
# Rubber-like finger and palm pads (friction ~1, typical of silicone on
# plastic); the rigid shell is smoother.
PAD_FRICTION = (1.0, 0.005, 0.0001)
SHELL_FRICTION = (0.5, 0.005, 0.0001)

FINGER_NAMES = ("f1", "f2", "f3")
