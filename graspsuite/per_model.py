"""Values looked up once per compiled model.

Element ids, addresses and masks depend on the compiled model alone. A task,
entity or controller builds them on first use and again only when composer
recompiles the model (``physics.model.ptr`` is then a new object; holding the
old one keeps its identity from being reused).
"""

from __future__ import annotations


class PerModel:
  """``PerModel(build)(physics)`` is ``build(physics)``, computed once per compiled model."""

  __slots__ = ("_build", "_model", "_value")

  def __init__(self, build):
    self._build = build
    self._model = None
    self._value = None

  def __call__(self, physics):
    model = physics.model.ptr
    if model is not self._model:
      self._value = self._build(physics)
      self._model = model
    return self._value
