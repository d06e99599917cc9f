"""Materials: hyperelastic laws, one function each (:mod:`.laws`), a material (a law,
its constants, K/mu: :mod:`.material`), material files and the shipped presets
(:mod:`.files`), homogeneous tests and their closed forms (:mod:`.homogeneous`), and the
fit of a law to test data (:mod:`.fit`)."""

from .files import PRESETS
from .material import Material

__all__ = ["PRESETS", "Material"]
