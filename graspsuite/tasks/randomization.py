"""Domain randomisation: factors of the world drawn anew every episode.

A :class:`Randomization` holds a distribution per factor and draws every
factor once per episode from the task's random state, in :data:`FACTORS`'
order, before the episode's own draws (placement, pushes), so that a world
seeded alike gives the same episode on either backend. Without factors it
draws nothing and the episodes are those of the unrandomised task.

The factors that live in the compiled model are applied by dm_control's
``composer.variation.PhysicsVariator`` (no recompile), each attribute as its
nominal value times the episode's draw (``noises.Multiplicative``):

- ``object_mass``: the object's mass and rotational inertia, ×draw (one draw
  for both: a uniformly denser or lighter object);
- ``friction``: the friction coefficients of every geom, ×draw. MuJoCo takes
  the larger of two touching geoms' coefficients, so scaling one surface
  alone (the object) leaves its contacts with rougher ones unchanged; scaling
  all scales every contact's coefficient by the draw;
- ``finger_torque``: the finger motors' gear and force limit, ×draw (a weaker
  or stronger hand for the same command; the 2 N·m bound becomes 2×draw);
- ``object_size``: the object's every length, ×draw, at the same mass: its
  geom's size and bounding radius and box, and its rotational inertia
  ×draw² (×draw² times the ``object_mass`` draw where both vary). The task
  scales the box its key points, placements and initial states come from
  (``GraspTask.object_scale``). Primitive props only: a mesh's scale is
  fixed when the model compiles.

The others the task reads from :attr:`Randomization.values`:

- ``push_force``: the scenario's disturbance pushes (the training pushes, the
  dynamic rows' push, the dynamic re-grasp's move-out push), ×draw; the test
  phases' shake pushes keep their 12 N and 15 N, the protocol's;
- ``key_point_noise``: the key-point noise σ in metres (absolute);
- ``visible_key_points``: how many of the 27 key points the partial view
  holds (absolute, a whole number; the paper's 13);
- ``action_latency``: control steps (0.02 s each) by which the robot carries
  out each command late (absolute, a whole number; :mod:`graspsuite.tasks.latency`);
- ``observation_latency``: control steps by which the policy's state is
  late (absolute, a whole number).

MuJoCo derives constants from the masses and actuators when it compiles a
model (the bodies' and joints' inverse weights that scale every contact's
softness, the actuators' acceleration gains). A varied model has them
recomputed (``mj_setConst``, on a scratch ``MjData`` so that the episode's
state is untouched): with the compiled ones, a cube of twice the mass meets
contacts scaled for the nominal cube, and under random actions 6 of 16 arm
worlds' episodes in 2000 steps went unstable (NaN in the hand's or the
object's joints); with them recomputed, none.

Each factor is given as ``[low, high]`` (uniform; ``low == high`` is a
fixed value, which draws nothing: a seeded trial's placement and the pushes
planned at its start stay those of the unvaried task, so a sweep over fixed
values compares the same trials) or as a ``composer.variation`` distribution, e.g.
``distributions.LogNormal(0.0, 0.3, single_sample=True)``.
"""

from __future__ import annotations

import collections.abc

import mujoco
from dm_control.composer.variation import PhysicsVariator, base, distributions, noises
from dm_control.composer.variation.variation_values import evaluate

from graspsuite.geometry import NUM_KEY_POINTS
from graspsuite.per_model import PerModel
from graspsuite.tasks.latency import MAX_DELAY_STEPS

# Drawn in this order (a factor added later goes last, so that the draws of
# the earlier ones stay those of the same seed).
FACTORS = ("object_mass", "friction", "finger_torque", "push_force", "key_point_noise",
           "visible_key_points", "action_latency", "observation_latency", "object_size")
# The factors that scale a nominal value (the others are absolute).
SCALE_FACTORS = ("object_mass", "friction", "finger_torque", "push_force", "object_size")
# The model factors that change constants MuJoCo derives at compile time
# (inverse weights from masses and inertias, acceleration gains from gears).
CONSTANT_FACTORS = ("object_mass", "finger_torque", "object_size")
# The geom fields that are lengths (a box's half sizes, a cylinder's radius
# and half height; the bounding sphere; the bounding box's centre and half sizes).
_GEOM_LENGTHS = ("size", "rbound", "aabb", "pos")
# The factors that take whole numbers, with their bounds.
WHOLE_FACTORS = {"visible_key_points": (1, NUM_KEY_POINTS),
                 "action_latency": (0, MAX_DELAY_STEPS),
                 "observation_latency": (0, MAX_DELAY_STEPS)}


class _Product(base.Variation):
  """The product of episode draws, each to its power: ``[(draw, power)]``."""

  def __init__(self, factors):
    self._factors = tuple(factors)

  def __call__(self, initial_value=None, current_value=None, random_state=None):
    value = 1.0
    for draw, power in self._factors:
      value *= draw.value ** power
    return value


class _EpisodeDraw(base.Variation):
  """A factor's value for the current episode: drawn once by :meth:`draw`, then
  the same for every attribute bound to it."""

  def __init__(self, distribution):
    self._distribution = distribution
    self.value = None

  def draw(self, random_state):
    self.value = float(evaluate(self._distribution, random_state=random_state))
    return self.value

  def __call__(self, initial_value=None, current_value=None, random_state=None):
    return self.value


def _distribution(name, spec):
  if isinstance(spec, base.Variation):
    return spec
  if (not isinstance(spec, collections.abc.Sequence) or isinstance(spec, str)
      or len(spec) != 2):
    raise ValueError(f"randomization.{name} must be [low, high] or a composer.variation "
                     f"distribution, got {spec!r}")
  low, high = (float(value) for value in spec)
  if name in WHOLE_FACTORS:
    least, most = WHOLE_FACTORS[name]
    if low != int(low) or high != int(high) or not least <= low <= high <= most:
      raise ValueError(f"randomization.{name} must be whole numbers {least} <= low <= high <= "
                       f"{most}, got {spec!r}")
    if low == high:  # a constant: evaluate() takes nothing from the random state for it
      return int(low)
    return distributions.UniformInteger(int(low), int(high) + 1, single_sample=True)
  if not 0.0 <= low <= high:
    raise ValueError(f"randomization.{name} must have 0 <= low <= high, got {spec!r}")
  if name in SCALE_FACTORS and low == 0.0:
    raise ValueError(f"randomization.{name} is a scale: low must be above 0, got {spec!r}")
  if low == high:  # a constant, as above
    return low
  return distributions.Uniform(low, high, single_sample=True)


class Randomization:
  """Per-episode draws of the factors named in ``factors`` (a mapping of
  factor name to its distribution; see the module docstring)."""

  def __init__(self, factors=None):
    factors = dict(factors or {})
    unknown = sorted(set(factors) - set(FACTORS))
    if unknown:
      raise ValueError(f"unknown randomization factors {unknown}; valid: {', '.join(FACTORS)}")
    self._draws = {name: _EpisodeDraw(_distribution(name, factors[name]))
                   for name in FACTORS if factors.get(name) is not None}
    self._variator = PhysicsVariator()
    self._scratch = PerModel(lambda physics: mujoco.MjData(physics.model.ptr))
    self._recompute_constants = any(name in self._draws for name in CONSTANT_FACTORS)

  def __bool__(self):
    return bool(self._draws)

  @property
  def factors(self):
    """The names of the randomised factors, in drawing order."""
    return tuple(self._draws)

  def bind(self, prop_body, prop_geoms, geoms, finger_actuators, prop_scalable=True):
    """Binds the model factors to the MJCF elements they vary: the object's
    body and geoms, every geom of the world and the finger motors.
    ``prop_scalable``: whether the object's geoms may change size (a
    primitive; a ValueError for ``object_size`` if not)."""
    draws = self._draws
    if "object_size" in draws and not prop_scalable:
      raise ValueError("randomization.object_size needs a primitive prop: a mesh's scale is "
                       "fixed when the model compiles (leave out ycb_root)")
    model_bindings = (("friction", geoms, ("friction",)),
                      ("finger_torque", finger_actuators, ("gear", "forcerange")),
                      ("object_size", prop_geoms, _GEOM_LENGTHS))
    for name, elements, attributes in model_bindings:
      if name in draws:
        scaled = noises.Multiplicative(draws[name])
        for element in elements:
          self._variator.bind_attributes(element, **{attribute: scaled
                                                     for attribute in attributes})
    # The body: mass with the mass draw, inertia with mass x size^2 (one binding).
    body = {}
    if "object_mass" in draws:
      body["mass"] = noises.Multiplicative(draws["object_mass"])
    inertia = [(draws[name], power) for name, power in (("object_mass", 1), ("object_size", 2))
               if name in draws]
    if inertia:
      body["inertia"] = noises.Multiplicative(_Product(inertia))
    if body:
      self._variator.bind_attributes(prop_body, **body)

  def apply(self, physics, random_state):
    """Draws every factor for a new episode and sets the model factors on
    ``physics``; the episode's values (:attr:`values`)."""
    for draw in self._draws.values():
      draw.draw(random_state)
    self._variator.apply_variations(physics, random_state)
    if self._recompute_constants:  # the constants of the varied model (module docstring)
      mujoco.mj_setConst(physics.model.ptr, self._scratch(physics))
    return self.values

  @property
  def values(self):
    """{factor: this episode's value} of the randomised factors."""
    return {name: draw.value for name, draw in self._draws.items()}

  def value(self, name, default):
    """This episode's value of ``name``, or ``default`` where it is not randomised."""
    draw = self._draws.get(name)
    return default if draw is None or draw.value is None else draw.value
